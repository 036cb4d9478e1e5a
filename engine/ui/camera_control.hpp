#pragma once
// Orbit, pan and zoom of the editor's camera (engine/render/camera.hpp conventions).
#include <glm/glm.hpp>

#include "engine/render/camera.hpp"

namespace engine::ui {

/// Turns the eye about the target: `delta` pixels of mouse motion, 0.3° per pixel.
void orbit(render::Camera& camera, const glm::dvec2& delta);
/// Slides eye and target in the view plane so that the point under the cursor follows it.
void pan(render::Camera& camera, const glm::dvec2& delta);
/// Moves the eye towards the target (steps > 0) or away, 15 % per step.
void zoom(render::Camera& camera, double steps);
/// Near and far planes around the sphere of `bounds` seen from the eye.
void fitDepthRange(render::Camera& camera, const render::Bounds& bounds);
/// Where the ray through `pixel` meets the plane through `point` facing the camera.
glm::dvec3 onViewPlane(const render::Camera& camera, const glm::dvec2& pixel,
                       const glm::dvec3& point);

}  // namespace engine::ui
