#pragma once
// Screen-space selection: vertices projected with the current camera, a CPU depth buffer for
// visibility, point-in-polygon for the lasso, rectangles, brush strokes and nearest-vertex
// picking. Plain data in, vertex ids or #V masks out; no window or GPU here.
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <glm/glm.hpp>

#include "arap/mesh.hpp"
#include "engine/render/camera.hpp"

namespace engine::ui {

/// Every vertex in pixel coordinates: (x, y, depth in [0, 1]); inFront is 0 for vertices at or
/// behind the near plane (their pixel position means nothing).
struct ScreenPoints {
  std::vector<glm::dvec3> pixels;     // #V
  std::vector<std::uint8_t> inFront;  // #V
};

ScreenPoints projectVertices(const render::Camera& camera, const arap::Positions& positions);

/// Even-odd rule; `polygon` is closed implicitly (last corner back to the first).
bool pointInPolygon(const glm::dvec2& p, std::span<const glm::dvec2> polygon);

/// #V mask: 1 for vertices in front of the camera whose projection lies in the polygon (seen or
/// hidden alike: the region of interest goes through the mesh).
std::vector<std::uint8_t> verticesInPolygon(const ScreenPoints& points,
                                            std::span<const glm::dvec2> polygon);

/// Ids of the vertices with visible[v] set whose projection lies in the rectangle spanned by
/// corners a and b (any order, borders included).
std::vector<std::uint32_t> verticesInRect(const ScreenPoints& points,
                                          std::span<const std::uint8_t> visible,
                                          const glm::dvec2& a, const glm::dvec2& b);

/// Ids of the vertices with visible[v] set (all when `visible` is empty) whose projection lies
/// within `radius` pixels of the segment from a to b: what a round brush of that radius covers
/// when dragged from a to b (a == b: one dab). Borders included.
std::vector<std::uint32_t> verticesNearSegment(const ScreenPoints& points,
                                               std::span<const std::uint8_t> visible,
                                               const glm::dvec2& a, const glm::dvec2& b,
                                               double radius);

/// #V mask of the vertices not hidden by a triangle, by a depth buffer of the camera's size
/// rasterised on the CPU. A vertex counts as visible when its depth is not behind the farthest
/// of the depth samples around its pixel (so vertices on silhouettes stay pickable).
std::vector<std::uint8_t> visibleVertices(const render::Camera& camera,
                                          const arap::Triangles& triangles,
                                          const ScreenPoints& points);

/// The vertex closest to `cursor` within `radius` pixels among those with mask[v] set (all when
/// the mask is empty); ties go to the nearer depth.
std::optional<std::uint32_t> nearestVertex(const ScreenPoints& points,
                                           std::span<const std::uint8_t> mask,
                                           const glm::dvec2& cursor, double radius);

/// Where a ray first meets the surface.
struct SurfaceHit {
  glm::dvec3 point{0.0};
  double distance = 0;       // along the ray
  std::uint32_t face = 0;    // triangle index
  std::uint32_t vertex = 0;  // the triangle's corner nearest to the point
};

/// The first triangle the ray crosses (either side), or nullopt. O(#F), no acceleration
/// structure: one call per wheel notch, press or frame's hover is a few milliseconds at 300k
/// triangles.
std::optional<SurfaceHit> castRay(const render::Ray& ray, const arap::Positions& positions,
                                  const arap::Triangles& triangles);

}  // namespace engine::ui
