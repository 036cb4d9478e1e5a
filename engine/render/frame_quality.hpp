#pragma once
// When a frame may be cheap: while the user drags or the view or the mesh moves, interactive
// frames (FrameSettings::interactive: one sample, no SSAO) keep the editor responsive; once
// nothing has moved by as much as half a pixel a frame for a few frames, frames are full quality
// again.
#include <algorithm>
#include <cmath>

#include "arap/mesh.hpp"
#include "engine/render/camera.hpp"

namespace engine::render {

class RestTracker {
 public:
  /// `stillFrames`: frames without motion before the mesh counts as at rest.
  explicit RestTracker(int stillFrames = 3) : stillFrames_(stillFrames) {}

  /// Feeds the frame about to be drawn: its camera, the pose drawn (#V × 3) and whether the user
  /// is in the middle of an interaction. True when the frame should be drawn at full quality.
  bool atRest(const Camera& camera, const arap::Positions& pose, bool interacting) {
    // Both compare with the last frame and keep this one: no short-circuit.
    const bool viewMoved = !sameView(camera);
    const bool poseChanged = poseMoved(camera, pose);
    still_ = interacting || viewMoved || poseChanged ? 0 : still_ + 1;
    return still_ >= stillFrames_;
  }

 private:
  bool sameView(const Camera& c) {
    const bool same = seen_ && c.eye == last_.eye && c.target == last_.target && c.up == last_.up &&
                      c.fovY == last_.fovY && c.width == last_.width && c.height == last_.height;
    last_ = c;
    seen_ = true;
    return same;
  }
  // Any vertex that moved by half a pixel (at the target's distance) since the last frame. Per
  // frame, so that a solver still creeping towards convergence counts as at rest.
  bool poseMoved(const Camera& c, const arap::Positions& pose) {
    bool moved = true;
    if (pose.rows() == lastPose_.rows() && pose.rows() > 0) {
      const double pixel = 2.0 * glm::length(c.eye - c.target) * std::tan(0.5 * c.fovY) /
                           double(std::max(c.height, 1u));
      const double limit = 0.5 * pixel;
      moved = (pose - lastPose_).rowwise().squaredNorm().maxCoeff() > limit * limit;
    }
    lastPose_ = pose;
    return moved;
  }

  int stillFrames_;
  int still_ = 0;
  bool seen_ = false;
  Camera last_;
  arap::Positions lastPose_;
};

}  // namespace engine::render
