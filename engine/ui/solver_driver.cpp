#include "engine/ui/solver_driver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace engine::ui {

SolverDriver::SolverDriver(const arap::ArapModel& model, arap::LocalStep& local)
    : model_(model), deformer_(model, local) {}

SolverDriver::~SolverDriver() {
  if (pending_.valid()) pending_.wait();
}

void SolverDriver::setConstraints(const arap::Constraints& constraints) {
  wanted_ = constraints;
  wantedMask_ = constraints.constrainedMask(model_.rest.vertexCount());
  if (std::none_of(wantedMask_.begin(), wantedMask_.end(), [](auto m) { return m != 0; })) {
    following_ = false;
    status_ = "no constraints yet";
    return;
  }
  if (wantedMask_ == installedMask_ && deformer_.system()) {
    deformer_.setTargets(wanted_);
    following_ = true;
    status_.clear();
    return;
  }
  following_ = false;
  if (pending_.valid()) return;  // poll() starts the next build when this one lands
  startBuild(wanted_, wantedMask_);
}

void SolverDriver::startBuild(const arap::Constraints& constraints,
                              std::vector<std::uint8_t> mask) {
  pendingConstraints_ = constraints;
  pendingMask_ = std::move(mask);
  status_.clear();
  // The model outlives the driver, whose destructor waits for the worker.
  pending_ = std::async(std::launch::async,
                        [this, mask = pendingMask_] { return arap::System::build(model_, mask); });
}

void SolverDriver::restorePose(const arap::Positions& pose) {
  deformer_.setPositions(pose);
  if (pending_.valid() || !following_) pendingPose_ = pose;
}

void SolverDriver::resetPose() {
  pendingPose_.reset();
  deformer_.resetPose();
}

void SolverDriver::poll(bool wait) {
  if (!pending_.valid()) return;
  if (!wait && pending_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  auto built = pending_.get();
  const bool anyWanted =
      std::any_of(wantedMask_.begin(), wantedMask_.end(), [](auto m) { return m != 0; });
  if (pendingMask_ != wantedMask_) {
    // The constrained set changed while this one was being built: drop it. The installed
    // system keeps serving (it may even be the wanted one again).
    if (anyWanted && !(wantedMask_ == installedMask_ && deformer_.system())) {
      startBuild(wanted_, wantedMask_);
      if (wait) poll(true);
    }
    return;
  }
  if (!built) {
    status_ = built.error().message;
    following_ = false;
    return;
  }
  ++builds_;
  installedMask_ = pendingMask_;
  deformer_.setSystem(std::move(built.value()), wanted_);
  following_ = true;
  status_.clear();
  if (pendingPose_) deformer_.setPositions(*pendingPose_);
  pendingPose_.reset();
}

StepStats SolverDriver::step(int iterations, double tolerance) {
  StepStats stats;
  if (!following_) return stats;
  double previous = -1;
  for (int i = 0; i < iterations; ++i) {
    const arap::IterationStats it = deformer_.iterate();
    ++stats.iterations;
    stats.localMs += it.localMs;
    stats.solveMs += it.globalMs;
    stats.energy = it.energy;
    if (tolerance > 0 && previous >= 0 && std::abs(it.energy - previous) <= tolerance * previous)
      break;
    previous = it.energy;
  }
  return stats;
}

double SolverDriver::energy() {
  return deformer_.energy();
}

}  // namespace engine::ui
