// RestTracker: interactive frames while something moves, full ones once all stood still.
#include <gtest/gtest.h>

#include "engine/render/frame_quality.hpp"

namespace engine::render {
namespace {

Camera testCamera() {
  Bounds b{glm::dvec3(-1.0), glm::dvec3(1.0)};
  return homeView(b, 1280, 800);
}

TEST(RestTracker, FullQualityAfterAFewStillFrames) {
  RestTracker tracker(3);
  const Camera camera = testCamera();
  arap::Positions pose = arap::Positions::Zero(4, 3);
  EXPECT_FALSE(tracker.atRest(camera, pose, false));  // first frame: nothing to compare with
  EXPECT_FALSE(tracker.atRest(camera, pose, false));
  EXPECT_FALSE(tracker.atRest(camera, pose, false));
  EXPECT_TRUE(tracker.atRest(camera, pose, false));
  EXPECT_TRUE(tracker.atRest(camera, pose, false));
  // A drag, even without motion yet, makes frames interactive at once.
  EXPECT_FALSE(tracker.atRest(camera, pose, true));
  EXPECT_FALSE(tracker.atRest(camera, pose, false));
}

TEST(RestTracker, MotionUnderHalfAPixelIsRest) {
  RestTracker tracker(1);
  const Camera camera = testCamera();
  const double pixel =
      2.0 * glm::length(camera.eye - camera.target) * std::tan(0.5 * camera.fovY) / camera.height;
  arap::Positions pose = arap::Positions::Zero(4, 3);
  (void)tracker.atRest(camera, pose, false);
  pose(2, 0) += 0.3 * pixel;
  EXPECT_TRUE(tracker.atRest(camera, pose, false));
  pose(2, 0) += 0.3 * pixel;  // creeping: each frame under half a pixel
  EXPECT_TRUE(tracker.atRest(camera, pose, false));
  pose(3, 1) += 2.0 * pixel;
  EXPECT_FALSE(tracker.atRest(camera, pose, false));
  EXPECT_TRUE(tracker.atRest(camera, pose, false));
}

TEST(RestTracker, ACameraMoveIsMotion) {
  RestTracker tracker(1);
  Camera camera = testCamera();
  const arap::Positions pose = arap::Positions::Zero(4, 3);
  (void)tracker.atRest(camera, pose, false);
  EXPECT_TRUE(tracker.atRest(camera, pose, false));
  camera.eye.x += 0.01;
  EXPECT_FALSE(tracker.atRest(camera, pose, false));
  EXPECT_TRUE(tracker.atRest(camera, pose, false));
  camera.width = 640;  // a resize
  EXPECT_FALSE(tracker.atRest(camera, pose, false));
}

}  // namespace
}  // namespace engine::render
