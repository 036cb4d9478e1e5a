#include "engine/ui/camera_control.hpp"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace engine::ui {

namespace {

constexpr double kOrbitRadiansPerPixel = 0.3 * 3.14159265358979323846 / 180.0;

glm::dvec3 rotateAbout(const glm::dvec3& v, const glm::dvec3& axis, double radians) {
  return glm::dvec3(glm::rotate(glm::dmat4(1.0), radians, axis) * glm::dvec4(v, 0.0));
}

}  // namespace

void orbit(render::Camera& camera, const glm::dvec2& delta, const glm::dvec3& pivot) {
  const glm::dvec3 forward = glm::normalize(camera.target - camera.eye);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.up));
  const glm::dvec3 up = glm::cross(right, forward);
  const double yaw = -delta.x * kOrbitRadiansPerPixel;
  const double pitch = -delta.y * kOrbitRadiansPerPixel;
  const glm::dvec3 right2 = rotateAbout(right, up, yaw);
  const auto turn = [&](const glm::dvec3& v) {
    return rotateAbout(rotateAbout(v, up, yaw), right2, pitch);
  };
  camera.eye = pivot + turn(camera.eye - pivot);
  camera.target = pivot + turn(camera.target - pivot);
  camera.up = glm::normalize(rotateAbout(up, right2, pitch));
}

void orbit(render::Camera& camera, const glm::dvec2& delta) {
  orbit(camera, delta, camera.target);
}

void pan(render::Camera& camera, const glm::dvec2& delta) {
  const glm::dvec3 a = onViewPlane(camera, {0.0, 0.0}, camera.target);
  const glm::dvec3 b = onViewPlane(camera, delta, camera.target);
  const glm::dvec3 shift = a - b;
  camera.eye += shift;
  camera.target += shift;
}

void zoom(render::Camera& camera, double steps, const glm::dvec3& focus) {
  const double scale = std::pow(0.85, steps);
  camera.eye = focus + (camera.eye - focus) * scale;
  camera.target = focus + (camera.target - focus) * scale;
}

void zoom(render::Camera& camera, double steps) {
  zoom(camera, steps, camera.target);
}

void fitDepthRange(render::Camera& camera, const render::Bounds& bounds) {
  // Depth along the view direction, not distance: after a pan or a zoom towards the cursor
  // the sphere is off the axis, and its nearest point is closer along the axis than its
  // centre's distance suggests.
  const glm::dvec3 forward = glm::normalize(camera.target - camera.eye);
  const double depth = glm::dot(bounds.center() - camera.eye, forward);
  const double radius = std::max(bounds.radius(), 1e-9);
  camera.farZ = std::max(depth + 1.5 * radius, radius);
  camera.nearZ = std::max(depth - 1.5 * radius, camera.farZ * 1e-4);
}

glm::dvec3 onViewPlane(const render::Camera& camera, const glm::dvec2& pixel,
                       const glm::dvec3& point) {
  const render::Ray ray = camera.unproject(pixel);
  const glm::dvec3 normal = glm::normalize(camera.target - camera.eye);
  const double denom = glm::dot(ray.direction, normal);
  if (std::abs(denom) < 1e-12) return point;
  const double t = glm::dot(point - ray.origin, normal) / denom;
  return ray.origin + t * ray.direction;
}

}  // namespace engine::ui
