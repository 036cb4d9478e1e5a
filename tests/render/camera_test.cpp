#include "engine/render/camera.hpp"

#include <cmath>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

namespace engine::render {
namespace {

constexpr double kPi = 3.14159265358979323846;

Bounds testBounds() {
  return {{-1.0, 0.5, 2.0}, {3.0, 2.5, 3.0}};
}

/// Distance from point c to the line through the ray.
double distanceToRay(const Ray& ray, const glm::dvec3& c) {
  const glm::dvec3 v = c - ray.origin;
  return glm::length(v - ray.direction * glm::dot(v, ray.direction));
}

TEST(Camera, HomeViewPlacement) {
  const Bounds b = testBounds();
  const double r = b.radius();
  const Camera wide = homeView(b, 1280, 800);
  EXPECT_NEAR(wide.fovY, kPi / 4, 1e-12);
  const double d = r / std::sin(kPi / 8);
  EXPECT_NEAR(glm::length(wide.eye - (b.center() + glm::dvec3(0, 0, d))), 0.0, 1e-12);
  EXPECT_NEAR(glm::length(wide.target - b.center()), 0.0, 1e-12);
  EXPECT_GT(wide.nearZ, 0.0);
  EXPECT_LT(wide.nearZ, d - r);
  EXPECT_GT(wide.farZ, d + r);

  // Taller than wide: θ is the horizontal field of view.
  const Camera tall = homeView(b, 500, 1000);
  const double thetaH = 2 * std::atan(std::tan(kPi / 8) * 0.5);
  EXPECT_NEAR(tall.eye.z - b.center().z, r / std::sin(thetaH / 2), 1e-12);
  EXPECT_NEAR(tall.fovY, kPi / 4, 1e-12);
}

TEST(Camera, HomeViewFramesTheBoundingSphere) {
  const Bounds b = testBounds();
  for (auto [w, h] : {std::pair{1280u, 800u}, std::pair{800u, 800u}, std::pair{400u, 900u}}) {
    const Camera c = homeView(b, w, h);
    // The rays through the middles of the edges along the shorter side touch the sphere; those
    // of the longer side pass outside it.
    const Ray top = c.unproject({w / 2.0, 0.0});
    const Ray left = c.unproject({0.0, h / 2.0});
    const double shorter =
        w >= h ? distanceToRay(top, b.center()) : distanceToRay(left, b.center());
    const double longer = w >= h ? distanceToRay(left, b.center()) : distanceToRay(top, b.center());
    EXPECT_NEAR(shorter, b.radius(), 1e-9) << w << "x" << h;
    EXPECT_GE(longer, b.radius() - 1e-9) << w << "x" << h;
    // The centre projects to the middle of the image.
    const glm::dvec3 mid = c.project(b.center());
    EXPECT_NEAR(mid.x, w / 2.0, 1e-9);
    EXPECT_NEAR(mid.y, h / 2.0, 1e-9);
  }
}

TEST(Camera, ProjectFollowsThePinholeFormula) {
  const Bounds b = testBounds();
  const Camera c = homeView(b, 1280, 800);
  const double f = 1.0 / std::tan(c.fovY / 2);
  for (const glm::dvec3 p :
       {glm::dvec3(0.3, 1.9, 2.2), glm::dvec3(-1, 0.5, 3), glm::dvec3(3, 2.5, 2)}) {
    const glm::dvec3 v = p - c.eye;  // the view is axis-aligned: camera frame = world frame
    const double x = c.width / 2.0 * (1 + f / c.aspect() * v.x / -v.z);
    const double y = c.height / 2.0 * (1 - f * v.y / -v.z);  // y down in pixels
    const glm::dvec3 q = c.project(p);
    EXPECT_NEAR(q.x, x, 1e-9);
    EXPECT_NEAR(q.y, y, 1e-9);
    EXPECT_GT(q.z, 0.0);
    EXPECT_LT(q.z, 1.0);
    // Unprojecting the pixel gives a ray through the point.
    EXPECT_NEAR(distanceToRay(c.unproject({q.x, q.y}), p), 0.0, 1e-9);
  }
  // +Y up in the world is up (smaller y) in the image.
  EXPECT_LT(c.project(b.center() + glm::dvec3(0, 0.5, 0)).y, 400.0);
}

TEST(Camera, DepthRangeIsZeroToOne) {
  const Camera c = homeView(testBounds(), 640, 480);
  const glm::dvec3 forward = glm::normalize(c.target - c.eye);
  EXPECT_NEAR(c.project(c.eye + forward * c.nearZ).z, 0.0, 1e-9);
  EXPECT_NEAR(c.project(c.eye + forward * c.farZ).z, 1.0, 1e-9);
}

TEST(Camera, MatchesGlmWithVulkanConventions) {
  const Camera c = homeView(testBounds(), 1280, 800);
  glm::dmat4 expected = glm::perspective(c.fovY, c.aspect(), c.nearZ, c.farZ);
  expected[1][1] *= -1;
  const glm::dmat4 p = c.projection();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) EXPECT_NEAR(p[i][j], expected[i][j], 1e-12) << i << "," << j;
}

}  // namespace
}  // namespace engine::render
