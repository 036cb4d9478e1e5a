#pragma once
// Orbit, pan and zoom of the editor's camera (engine/render/camera.hpp conventions).
#include <glm/glm.hpp>

#include "engine/render/camera.hpp"

namespace engine::ui {

/// Turns eye and target about `pivot`: `delta` pixels of mouse motion, 0.3° per pixel
/// (horizontal motion about the view's up, vertical about its right).
void orbit(render::Camera& camera, const glm::dvec2& delta, const glm::dvec3& pivot);
/// The same about the target.
void orbit(render::Camera& camera, const glm::dvec2& delta);
/// Slides eye and target in the view plane so that the point under the cursor follows it.
void pan(render::Camera& camera, const glm::dvec2& delta);
/// Scales eye and target about `focus` by 0.85^steps: towards it for steps > 0, away for
/// steps < 0. A focus under the cursor stays under it, and n steps in then n out give back
/// the camera.
void zoom(render::Camera& camera, double steps, const glm::dvec3& focus);
/// The same towards the target.
void zoom(render::Camera& camera, double steps);
/// Near and far planes around the sphere of `bounds` seen from the eye, with a margin of half
/// a radius (the home view's planes when the eye is there). From inside the sphere the near
/// plane comes down to 1e-4 of the far one.
void fitDepthRange(render::Camera& camera, const render::Bounds& bounds);
/// Where the ray through `pixel` meets the plane through `point` facing the camera.
glm::dvec3 onViewPlane(const render::Camera& camera, const glm::dvec2& pixel,
                       const glm::dvec3& point);

}  // namespace engine::ui
