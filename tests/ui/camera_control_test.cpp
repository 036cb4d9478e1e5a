// Camera control: zoom about a focus, orbit about a pivot, and depth planes that follow.
#include <gtest/gtest.h>

#include "arap/generate.hpp"
#include "arap/scenario.hpp"
#include "engine/render/camera.hpp"
#include "engine/ui/camera_control.hpp"
#include "engine/ui/selection.hpp"

namespace engine::ui {
namespace {

/// Every vertex of `mesh` in front of the camera, inside the image and the depth range.
int clippedVertices(const render::Camera& camera, const arap::Positions& p) {
  int clipped = 0;
  for (Eigen::Index v = 0; v < p.rows(); ++v) {
    const glm::dvec3 s = camera.project({p(v, 0), p(v, 1), p(v, 2)});
    if (s.x < 0 || s.y < 0 || s.x > camera.width || s.y > camera.height || s.z <= 0 || s.z >= 1)
      ++clipped;
  }
  return clipped;
}

TEST(CameraControl, TenNotchesOutAndInKeepTheMeshWhole) {
  const arap::Mesh tube = arap::makeTube();
  const render::Bounds bounds = render::boundsOf(tube.positions);
  render::Camera camera = render::homeView(bounds, 640, 480);
  const render::Camera home = camera;
  const glm::dvec2 cursor(400, 260);
  for (int i = 0; i < 10; ++i) {
    zoom(camera, -1.0, onViewPlane(camera, cursor, camera.target));
    fitDepthRange(camera, bounds);
    EXPECT_EQ(clippedVertices(camera, tube.positions), 0) << "out " << i + 1;
  }
  for (int i = 0; i < 10; ++i) {
    zoom(camera, 1.0, onViewPlane(camera, cursor, camera.target));
    fitDepthRange(camera, bounds);
  }
  EXPECT_NEAR(glm::length(camera.eye - home.eye), 0.0, 1e-9);
  EXPECT_EQ(clippedVertices(camera, tube.positions), 0);
  // The home view's planes are what fitting gives there.
  EXPECT_NEAR(camera.nearZ, home.nearZ, 1e-9);
  EXPECT_NEAR(camera.farZ, home.farZ, 1e-9);
}

TEST(CameraControl, ZoomingInNeverCutsThePointUnderTheCursor) {
  const arap::Mesh tube = arap::makeTube();
  const render::Bounds bounds = render::boundsOf(tube.positions);
  render::Camera camera = render::homeView(bounds, 640, 480);
  const glm::dvec2 cursor(330, 250);
  auto hit = castRay(camera.unproject(cursor), tube.positions, tube.triangles);
  ASSERT_TRUE(hit);
  for (int i = 0; i < 15; ++i) {
    zoom(camera, 1.0, hit->point);
    fitDepthRange(camera, bounds);
    const glm::dvec3 s = camera.project(hit->point);
    EXPECT_GT(s.z, 0.0) << i;
    EXPECT_LT(s.z, 1.0) << i;
    EXPECT_NEAR(s.x, cursor.x, 1e-6);
    // Behind it, the far side of the tube is still inside the far plane.
    const auto far = castRay({hit->point + 1e-6 * camera.unproject(cursor).direction,
                              camera.unproject(cursor).direction},
                             tube.positions, tube.triangles);
    ASSERT_TRUE(far);
    EXPECT_LT(camera.project(far->point).z, 1.0);
  }
}

TEST(CameraControl, DepthRangeAfterAPanUsesDepthNotDistance) {
  const arap::Mesh tube = arap::makeTube();
  const render::Bounds bounds = render::boundsOf(tube.positions);
  render::Camera camera = render::homeView(bounds, 800, 600);
  // Pan far to one side: the sphere is off the axis.
  pan(camera, {-350.0, 0.0});
  fitDepthRange(camera, bounds);
  const glm::dvec3 forward = glm::normalize(camera.target - camera.eye);
  for (Eigen::Index v = 0; v < tube.positions.rows(); ++v) {
    const glm::dvec3 p(tube.positions(v, 0), tube.positions(v, 1), tube.positions(v, 2));
    const double depth = glm::dot(p - camera.eye, forward);
    EXPECT_GT(depth, camera.nearZ);
    EXPECT_LT(depth, camera.farZ);
  }
}

TEST(CameraControl, OrbitKeepsThePivotsDistance) {
  const arap::Mesh tube = arap::makeTube();
  render::Camera camera = render::homeView(render::boundsOf(tube.positions), 640, 480);
  const glm::dvec3 pivot(0.9, 0.1, 0.2);
  const double eyeDistance = glm::length(camera.eye - pivot);
  const double targetDistance = glm::length(camera.target - pivot);
  orbit(camera, {120.0, -45.0}, pivot);
  EXPECT_NEAR(glm::length(camera.eye - pivot), eyeDistance, 1e-9);
  EXPECT_NEAR(glm::length(camera.target - pivot), targetDistance, 1e-9);
  EXPECT_NEAR(glm::length(camera.up), 1.0, 1e-12);
  EXPECT_NEAR(glm::dot(camera.up, glm::normalize(camera.target - camera.eye)), 0.0, 1e-9);
}

}  // namespace
}  // namespace engine::ui
