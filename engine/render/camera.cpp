#include "engine/render/camera.hpp"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace engine::render {

void Bounds::extend(const Bounds& other) {
  min = glm::min(min, other.min);
  max = glm::max(max, other.max);
}

Bounds boundsOf(const arap::Positions& positions) {
  Bounds b;
  if (positions.rows() == 0) return b;
  b.min = b.max = glm::dvec3(positions(0, 0), positions(0, 1), positions(0, 2));
  for (Eigen::Index i = 1; i < positions.rows(); ++i) {
    glm::dvec3 p(positions(i, 0), positions(i, 1), positions(i, 2));
    b.min = glm::min(b.min, p);
    b.max = glm::max(b.max, p);
  }
  return b;
}

glm::dmat4 Camera::view() const {
  return glm::lookAt(eye, target, up);
}

double Camera::orthoHalfHeight() const {
  return glm::length(target - eye) * std::tan(0.5 * fovY);
}

glm::dmat4 Camera::projection() const {
  if (orthographic) {
    const double h = orthoHalfHeight();
    glm::dmat4 p(1.0);
    p[0][0] = 1.0 / (h * aspect());
    p[1][1] = -1.0 / h;  // y down, as below
    p[2][2] = 1.0 / (nearZ - farZ);
    p[3][2] = nearZ / (nearZ - farZ);
    return p;
  }
  const double f = 1.0 / std::tan(0.5 * fovY);
  glm::dmat4 p(0.0);
  p[0][0] = f / aspect();
  p[1][1] = -f;  // Vulkan's framebuffer y points down
  p[2][2] = farZ / (nearZ - farZ);
  p[2][3] = -1.0;
  p[3][2] = nearZ * farZ / (nearZ - farZ);
  return p;
}

glm::dvec3 Camera::project(const glm::dvec3& world) const {
  const glm::dvec4 clip = viewProjection() * glm::dvec4(world, 1.0);
  const glm::dvec3 ndc = glm::dvec3(clip) / clip.w;
  return {(ndc.x + 1.0) * 0.5 * width, (ndc.y + 1.0) * 0.5 * height, ndc.z};
}

Ray Camera::unproject(const glm::dvec2& pixel) const {
  // Direction in view space through the pixel, then rotated into the world.
  const double t = std::tan(0.5 * fovY);
  const double x = (2.0 * pixel.x / width - 1.0) * t * aspect();
  const double y = (1.0 - 2.0 * pixel.y / height) * t;
  const glm::dmat3 toWorld = glm::transpose(glm::dmat3(view()));
  if (orthographic) {
    // Parallel rays from the eye's plane, offset as the pixel is in the target's plane.
    const double d = glm::length(target - eye);
    return {eye + toWorld * glm::dvec3(x * d, y * d, 0.0), toWorld * glm::dvec3(0.0, 0.0, -1.0)};
  }
  return {eye, glm::normalize(toWorld * glm::dvec3(x, y, -1.0))};
}

Camera homeView(const Bounds& bounds, std::uint32_t width, std::uint32_t height) {
  Camera c;
  c.width = std::max(width, 1u);
  c.height = std::max(height, 1u);
  c.fovY = glm::radians(45.0);
  // Field of view across the shorter side of the image.
  const double theta =
      c.width >= c.height ? c.fovY : 2.0 * std::atan(std::tan(0.5 * c.fovY) * c.aspect());
  double r = bounds.radius();
  if (!(r > 0.0)) r = 1.0;  // a single point or an empty mesh: any scale will do
  const double d = r / std::sin(0.5 * theta);
  c.target = bounds.center();
  c.eye = c.target + glm::dvec3(0.0, 0.0, d);
  c.up = {0.0, 1.0, 0.0};
  c.nearZ = d - 1.5 * r;  // d ≥ r / sin(22.5°) ≈ 2.6 r, so this stays positive
  c.farZ = d + 1.5 * r;
  return c;
}

}  // namespace engine::render
