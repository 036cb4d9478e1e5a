#include "arap/deformer.hpp"

#include <cassert>
#include <cmath>

namespace arap {

namespace {

double msSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace

Deformer::Deformer(const ArapModel& model, LocalStep& local)
    : model_(model), local_(local), positions_(model.rest.positions) {}

Result<void> Deformer::setConstraints(const Constraints& constraints, SolverKind kind) {
  if (auto valid = constraints.validate(model_.rest.vertexCount()); !valid) return valid;
  auto system = System::build(model_, constraints.constrainedMask(model_.rest.vertexCount()), kind);
  if (!system) return system.error();
  setSystem(std::move(system.value()), constraints);
  return {};
}

void Deformer::setSystem(std::shared_ptr<const System> system, const Constraints& constraints) {
  system_ = std::move(system);
  setTargets(constraints);
}

void Deformer::setTargets(const Constraints& constraints) {
  constraints_ = constraints;
  constraints_.applyTargets(model_.rest.positions, positions_);
  fitValid_ = false;
}

void Deformer::ensureFit() {
  if (fitValid_) return;
  const auto start = std::chrono::steady_clock::now();
  local_.fit(positions_, FitRequest{.rhs = &rhs_, .energy = &energy_});
  fitMs_ += msSince(start);
  fitValid_ = true;
}

IterationStats Deformer::iterate() {
  assert(system_ && "setConstraints or setSystem first");
  IterationStats stats;
  fitMs_ = 0;
  ensureFit();  // R(p_{k−1}) and b, unless the last iteration already fitted them
  const auto start = std::chrono::steady_clock::now();
  system_->solve(rhs_, positions_);
  stats.globalMs = msSince(start);
  // Fitting the new positions now gives this iteration's energy and the next right-hand side.
  fitValid_ = false;
  ensureFit();
  stats.localMs = fitMs_;
  stats.energy = energy_;
  return stats;
}

std::vector<IterationStats> Deformer::run(
    int maxIterations, double tolerance,
    const std::function<void(int, const IterationStats&)>& progress) {
  std::vector<IterationStats> out;
  double previous = energy();
  for (int k = 0; k < maxIterations; ++k) {
    out.push_back(iterate());
    if (progress) progress(k + 1, out.back());
    const double current = out.back().energy;
    if (tolerance > 0 && std::abs(current - previous) <= tolerance * std::abs(previous)) break;
    previous = current;
  }
  return out;
}

void Deformer::resetPose() {
  setPositions(model_.rest.positions);
}

void Deformer::setPositions(const Positions& positions) {
  assert(positions.rows() == model_.rest.positions.rows());
  positions_ = positions;
  constraints_.applyTargets(model_.rest.positions, positions_);
  fitValid_ = false;
}

double Deformer::energy() {
  fitMs_ = 0;
  ensureFit();
  return energy_;
}

}  // namespace arap
