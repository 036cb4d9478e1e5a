#include "engine/ui/solver_driver.hpp"

#include <algorithm>

namespace engine::ui {

SolverDriver::SolverDriver(const arap::ArapModel& model, arap::LocalStep& local,
                           arap::SessionOptions options)
    : model_(model),
      options_(options),
      session_(std::make_unique<arap::Session>(model, local, options)) {
  snapshot_ = session_->latest();
  pose_ = snapshot_.positions;
}

SolverDriver::~SolverDriver() = default;

void SolverDriver::setConstraints(const arap::Constraints& constraints) {
  stopConverge();
  wanted_ = constraints;
  auto mask = constraints.constrainedMask(model_.rest.vertexCount());
  const bool newSet = mask != wantedMask_;
  wantedMask_ = std::move(mask);
  anyConstraint_ = std::any_of(wantedMask_.begin(), wantedMask_.end(), [](auto m) { return m; });
  // With nothing constrained the session refuses the system and stops iterating; status()
  // reports the editor's starting state instead of that refusal.
  const std::uint64_t change = session_->setConstraints(constraints);
  if (newSet) {
    maskChanging_ = true;
    maskChange_ = change;
  }
}

void SolverDriver::restorePose(const arap::Positions& pose) {
  stopConverge();
  auto shown = std::make_shared<arap::Positions>(pose);
  if (anyConstraint_) wanted_.applyTargets(model_.rest.positions, *shown);
  pose_ = std::move(shown);
  poseChange_ = session_->setPose(pose);
}

void SolverDriver::resetPose() {
  restorePose(model_.rest.positions);
}

void SolverDriver::poll(bool wait) {
  // New targets alone are not waited for: a replayed drag shows what the worker has, as a
  // live one does, instead of waiting for an iteration on each frame's targets.
  snapshot_ =
      wait ? session_->waitUntilTaken(std::max(maskChange_, poseChange_)) : session_->latest();
  if (snapshot_.change >= maskChange_) maskChanging_ = false;
  // A snapshot from before our last pose change would show the old pose for a frame.
  if (snapshot_.change >= poseChange_) pose_ = snapshot_.positions;
}

StepStats SolverDriver::update() {
  poll(false);
  StepStats stats;
  if (snapshot_.version != lastVersion_ && following()) {
    stats.iterations = snapshot_.iterations;  // since the last change; the panel plots rates
    stats.localMs = snapshot_.last.localMs;
    stats.solveMs = snapshot_.last.globalMs;
  }
  stats.energy = snapshot_.energy;
  lastVersion_ = snapshot_.version;
  if (!snapshot_.fallback.empty() && !fallbackSaid_) {
    stats.notice = snapshot_.fallback;
    fallbackSaid_ = true;
  }
  // Idle having taken in the converge's options: converged under its tolerance, at its
  // iteration limit, or refused.
  if (converging_ && snapshot_.change >= convergeChange_ && snapshot_.idle) {
    stopConverge();
    stats.convergeEnded = true;
    stats.iterations = snapshot_.iterations;
  }
  return stats;
}

void SolverDriver::startConverge(double tolerance, int maxIterations) {
  if (!anyConstraint_) return;
  arap::SessionOptions once = options_;
  once.deformer.tolerance = tolerance;
  once.maxIterations = maxIterations;
  convergeChange_ = session_->setOptions(once);
  convergeTolerance_ = tolerance;
  converging_ = true;
}

void SolverDriver::stopConverge() {
  if (!converging_) return;
  converging_ = false;
  session_->setOptions(options_);  // the session's own rule again (it stops at once if met)
}

StepStats SolverDriver::converge(double tolerance, int maxIterations) {
  StepStats stats;
  if (!anyConstraint_) return stats;
  converging_ = false;  // this one supersedes a converge in progress
  arap::SessionOptions once = options_;
  once.deformer.tolerance = tolerance;
  once.maxIterations = maxIterations;
  session_->setOptions(once);
  const auto done = session_->wait();
  session_->setOptions(options_);  // the session's own rule again (it stops at once if met)
  snapshot_ = done;
  maskChanging_ = false;
  pose_ = done.positions;
  stats.iterations = done.iterations;
  stats.localMs = done.last.localMs;
  stats.solveMs = done.last.globalMs;
  stats.energy = done.energy;
  lastVersion_ = done.version;
  return stats;
}

void SolverDriver::setTolerance(double tolerance) {
  if (tolerance == options_.deformer.tolerance) return;
  converging_ = false;
  options_.deformer.tolerance = tolerance;
  session_->setOptions(options_);
}

void SolverDriver::setAcceleration(arap::Acceleration acceleration) {
  if (acceleration == options_.deformer.acceleration) return;
  converging_ = false;
  options_.deformer.acceleration = acceleration;
  session_->setOptions(options_);
}

bool SolverDriver::rebuilding() const {
  return anyConstraint_ && (snapshot_.factoring || maskChanging_);
}

bool SolverDriver::following() const {
  return anyConstraint_ && !rebuilding() && snapshot_.error.empty() && snapshot_.system;
}

std::string SolverDriver::status() const {
  if (!anyConstraint_) return "no constraints yet";
  if (following() || rebuilding()) return {};
  return snapshot_.error;
}

}  // namespace engine::ui
