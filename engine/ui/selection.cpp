#include "engine/ui/selection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace engine::ui {

ScreenPoints projectVertices(const render::Camera& camera, const arap::Positions& positions) {
  const std::size_t n = static_cast<std::size_t>(positions.rows());
  ScreenPoints out;
  out.pixels.resize(n);
  out.inFront.resize(n);
  const glm::dmat4 view = camera.view();
  for (std::size_t v = 0; v < n; ++v) {
    const glm::dvec3 p(positions(Eigen::Index(v), 0), positions(Eigen::Index(v), 1),
                       positions(Eigen::Index(v), 2));
    const double viewDepth = -(view * glm::dvec4(p, 1.0)).z;
    out.inFront[v] = viewDepth > camera.nearZ ? 1 : 0;
    if (out.inFront[v]) out.pixels[v] = camera.project(p);
  }
  return out;
}

bool pointInPolygon(const glm::dvec2& p, std::span<const glm::dvec2> polygon) {
  bool inside = false;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const glm::dvec2& a = polygon[i];
    const glm::dvec2& b = polygon[j];
    if ((a.y > p.y) != (b.y > p.y)) {
      const double x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
      if (p.x < x) inside = !inside;
    }
  }
  return inside;
}

std::vector<std::uint8_t> verticesInPolygon(const ScreenPoints& points,
                                            std::span<const glm::dvec2> polygon) {
  std::vector<std::uint8_t> mask(points.pixels.size(), 0);
  if (polygon.size() < 3) return mask;
  for (std::size_t v = 0; v < mask.size(); ++v)
    if (points.inFront[v]) mask[v] = pointInPolygon(glm::dvec2(points.pixels[v]), polygon);
  return mask;
}

std::vector<std::uint32_t> verticesInRect(const ScreenPoints& points,
                                          std::span<const std::uint8_t> visible,
                                          const glm::dvec2& a, const glm::dvec2& b) {
  const glm::dvec2 lo = glm::min(a, b);
  const glm::dvec2 hi = glm::max(a, b);
  std::vector<std::uint32_t> ids;
  for (std::size_t v = 0; v < points.pixels.size(); ++v) {
    if (!points.inFront[v] || (!visible.empty() && !visible[v])) continue;
    const glm::dvec3& p = points.pixels[v];
    if (p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y)
      ids.push_back(static_cast<std::uint32_t>(v));
  }
  return ids;
}

std::vector<std::uint32_t> verticesNearSegment(const ScreenPoints& points,
                                               std::span<const std::uint8_t> visible,
                                               const glm::dvec2& a, const glm::dvec2& b,
                                               double radius) {
  const glm::dvec2 ab = b - a;
  const double len2 = glm::dot(ab, ab);
  const glm::dvec2 lo = glm::min(a, b) - radius, hi = glm::max(a, b) + radius;
  std::vector<std::uint32_t> ids;
  for (std::size_t v = 0; v < points.pixels.size(); ++v) {
    if (!points.inFront[v] || (!visible.empty() && !visible[v])) continue;
    const glm::dvec2 p(points.pixels[v]);
    if (p.x < lo.x || p.y < lo.y || p.x > hi.x || p.y > hi.y) continue;
    const double s = len2 > 0 ? glm::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
    const glm::dvec2 d = p - (a + s * ab);
    if (glm::dot(d, d) <= radius * radius) ids.push_back(static_cast<std::uint32_t>(v));
  }
  return ids;
}

namespace {

/// Nearest depth per pixel (row-major, 1 = background).
std::vector<float> rasterizeDepth(const render::Camera& camera, const arap::Triangles& triangles,
                                  const ScreenPoints& points) {
  const int w = static_cast<int>(camera.width);
  const int h = static_cast<int>(camera.height);
  std::vector<float> depth(std::size_t(w) * std::size_t(h), 1.0f);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const std::uint32_t i0 = triangles(f, 0), i1 = triangles(f, 1), i2 = triangles(f, 2);
    if (!points.inFront[i0] || !points.inFront[i1] || !points.inFront[i2]) continue;
    const glm::dvec3 a = points.pixels[i0], b = points.pixels[i1], c = points.pixels[i2];
    const double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (std::abs(area) < 1e-12) continue;
    const int x0 = std::max(0, int(std::floor(std::min({a.x, b.x, c.x}))));
    const int x1 = std::min(w - 1, int(std::ceil(std::max({a.x, b.x, c.x}))));
    const int y0 = std::max(0, int(std::floor(std::min({a.y, b.y, c.y}))));
    const int y1 = std::min(h - 1, int(std::ceil(std::max({a.y, b.y, c.y}))));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double wa = ((b.x - px) * (c.y - py) - (b.y - py) * (c.x - px)) / area;
        const double wb = ((c.x - px) * (a.y - py) - (c.y - py) * (a.x - px)) / area;
        const double wc = 1.0 - wa - wb;
        if (wa < 0 || wb < 0 || wc < 0) continue;
        const float d = float(wa * a.z + wb * b.z + wc * c.z);
        float& slot = depth[std::size_t(y) * std::size_t(w) + std::size_t(x)];
        slot = std::min(slot, d);
      }
    }
  }
  return depth;
}

}  // namespace

std::vector<std::uint8_t> visibleVertices(const render::Camera& camera,
                                          const arap::Triangles& triangles,
                                          const ScreenPoints& points) {
  const std::vector<float> depth = rasterizeDepth(camera, triangles, points);
  const int w = static_cast<int>(camera.width);
  const int h = static_cast<int>(camera.height);
  std::vector<std::uint8_t> visible(points.pixels.size(), 0);
  for (std::size_t v = 0; v < visible.size(); ++v) {
    if (!points.inFront[v]) continue;
    const glm::dvec3& p = points.pixels[v];
    const int cx = int(std::floor(p.x)), cy = int(std::floor(p.y));
    if (cx < 0 || cy < 0 || cx >= w || cy >= h) continue;
    float farthest = 0;
    for (int y = std::max(0, cy - 1); y <= std::min(h - 1, cy + 1); ++y)
      for (int x = std::max(0, cx - 1); x <= std::min(w - 1, cx + 1); ++x)
        farthest = std::max(farthest, depth[std::size_t(y) * std::size_t(w) + std::size_t(x)]);
    // Depth is stored as float; allow for its rounding.
    visible[v] = p.z <= double(farthest) + 1e-6 ? 1 : 0;
  }
  return visible;
}

std::optional<std::uint32_t> nearestVertex(const ScreenPoints& points,
                                           std::span<const std::uint8_t> mask,
                                           const glm::dvec2& cursor, double radius) {
  std::optional<std::uint32_t> best;
  double bestDistance = radius * radius;
  double bestDepth = std::numeric_limits<double>::infinity();
  for (std::size_t v = 0; v < points.pixels.size(); ++v) {
    if (!points.inFront[v] || (!mask.empty() && !mask[v])) continue;
    const glm::dvec2 d = glm::dvec2(points.pixels[v]) - cursor;
    const double d2 = glm::dot(d, d);
    if (d2 < bestDistance || (d2 == bestDistance && points.pixels[v].z < bestDepth)) {
      best = static_cast<std::uint32_t>(v);
      bestDistance = d2;
      bestDepth = points.pixels[v].z;
    }
  }
  return best;
}

std::optional<SurfaceHit> castRay(const render::Ray& ray, const arap::Positions& positions,
                                  const arap::Triangles& triangles) {
  // Möller and Trumbore, "Fast, minimum storage ray/triangle intersection" (1997).
  const auto at = [&](std::uint32_t v) {
    return glm::dvec3(positions(Eigen::Index(v), 0), positions(Eigen::Index(v), 1),
                      positions(Eigen::Index(v), 2));
  };
  std::optional<SurfaceHit> best;
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const glm::dvec3 a = at(triangles(f, 0)), b = at(triangles(f, 1)), c = at(triangles(f, 2));
    const glm::dvec3 e1 = b - a, e2 = c - a;
    const glm::dvec3 p = glm::cross(ray.direction, e2);
    const double det = glm::dot(e1, p);
    if (std::abs(det) < 1e-300) continue;
    const double inv = 1.0 / det;
    const glm::dvec3 s = ray.origin - a;
    const double u = glm::dot(s, p) * inv;
    if (u < 0.0 || u > 1.0) continue;
    const glm::dvec3 q = glm::cross(s, e1);
    const double v = glm::dot(ray.direction, q) * inv;
    if (v < 0.0 || u + v > 1.0) continue;
    const double t = glm::dot(e2, q) * inv;
    if (t <= 0.0 || (best && t >= best->distance)) continue;
    SurfaceHit hit;
    hit.distance = t;
    hit.point = ray.origin + t * ray.direction;
    hit.face = std::uint32_t(f);
    const double w[3] = {1.0 - u - v, u, v};
    const int corner = w[0] >= w[1] && w[0] >= w[2] ? 0 : (w[1] >= w[2] ? 1 : 2);
    hit.vertex = triangles(f, corner);
    best = hit;
  }
  return best;
}

}  // namespace engine::ui
