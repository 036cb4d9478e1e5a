#pragma once
// Camera math shared by the renderer, the editor and the tests; no Vulkan here.
//
// Conventions: right-handed world, the camera looks along its local −Z with +Y up. Clip space is
// Vulkan's: depth in [0, 1] and y pointing down, so the projection below already carries the
// y flip (the same as glm::perspective with GLM_FORCE_DEPTH_ZERO_TO_ONE and proj[1][1] negated).
// Pixel coordinates: x to the right, y down, (0, 0) at the top-left corner of the image, pixel
// (i, j) covering [i, i + 1) × [j, j + 1), so its centre is at (i + 0.5, j + 0.5).
#include <cstdint>

#include <glm/glm.hpp>

#include "arap/mesh.hpp"

namespace engine::render {

struct Bounds {
  glm::dvec3 min{0.0};
  glm::dvec3 max{0.0};

  glm::dvec3 center() const { return 0.5 * (min + max); }
  /// Half the diagonal: the radius of the sphere through the box's corners.
  double radius() const { return 0.5 * glm::length(max - min); }
  /// Grows the box to hold `other`.
  void extend(const Bounds& other);
};

/// Bounding box of #V by 3 positions (a zero box at the origin when there are none).
Bounds boundsOf(const arap::Positions& positions);

struct Ray {
  glm::dvec3 origin{0.0};
  glm::dvec3 direction{0.0, 0.0, -1.0};  // unit length
};

struct Camera {
  glm::dvec3 eye{0.0, 0.0, 1.0};
  glm::dvec3 target{0.0};
  glm::dvec3 up{0.0, 1.0, 0.0};
  double fovY = 0.7853981633974483;  // vertical field of view, radians (45°)
  double nearZ = 0.1;                // distances along the view direction, > 0
  double farZ = 100.0;
  std::uint32_t width = 1;  // image size in pixels
  std::uint32_t height = 1;
  // Parallel projection (a planar mesh's top view). It shows what the perspective one shows in
  // the plane through the target: half the image height spans |target − eye|·tan(fovY/2), so
  // zooming (which scales eye and target about a point) and panning work unchanged.
  bool orthographic = false;

  double aspect() const { return double(width) / double(height); }
  /// World units from the centre to the top edge of an orthographic image.
  double orthoHalfHeight() const;
  /// World to view (camera at the origin looking along −Z).
  glm::dmat4 view() const;
  /// View to Vulkan clip space: depth 0 at nearZ, 1 at farZ; y down.
  glm::dmat4 projection() const;
  glm::dmat4 viewProjection() const { return projection() * view(); }

  /// Pixel coordinates (x, y) of a world point and its depth in [0, 1] (as the depth buffer
  /// stores it). Only meaningful for points in front of the camera.
  glm::dvec3 project(const glm::dvec3& world) const;
  /// The ray from the eye through a pixel position (x, y) in pixel coordinates.
  Ray unproject(const glm::dvec2& pixel) const;
};

/// The home view: looks at the box's centre c along −Z with +Y up, 45° vertical field of view,
/// from c + (0, 0, d) with d = r / sin(θ/2), r = bounds.radius() and θ the field of view across
/// the shorter side of the image (45° when the image is at least as wide as tall, else the
/// horizontal field of view). The bounding sphere then touches the edges along the shorter
/// side. Near and far planes enclose the sphere with a margin of half a radius.
Camera homeView(const Bounds& bounds, std::uint32_t width, std::uint32_t height);

}  // namespace engine::render
