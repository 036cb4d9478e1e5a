#pragma once
// The deformation loop: local step, then global step, warm-started from the last positions.
#include <chrono>
#include <functional>
#include <memory>
#include <vector>

#include "arap/constraints.hpp"
#include "arap/local_step.hpp"
#include "arap/model.hpp"
#include "arap/system.hpp"

namespace arap {

struct IterationStats {
  double energy = 0;    // E after this iteration (rotations refit to the new positions)
  double localMs = 0;   // local step (rotation fit + right-hand side)
  double globalMs = 0;  // solve and scatter
};

class Deformer {
 public:
  /// `model` and `local` must outlive the deformer; `local` must have been made for `model`.
  Deformer(const ArapModel& model, LocalStep& local);

  /// Builds and factors a system for the constraints' constrained set (synchronously), then
  /// applies the targets. Fails without changing anything when the system is refused.
  Result<void> setConstraints(const Constraints& constraints, SolverKind kind = SolverKind::Auto);
  /// Installs a system built elsewhere (e.g. on a worker thread) for these constraints.
  void setSystem(std::shared_ptr<const System> system, const Constraints& constraints);
  /// Moves targets without refactoring; the constrained set must equal the system's.
  void setTargets(const Constraints& constraints);

  /// Runs one local/global iteration.
  IterationStats iterate();
  /// Runs up to `maxIterations`, stopping early when |E_k − E_{k−1}| ≤ tolerance · E_{k−1}
  /// (tolerance ≤ 0 never stops early). `progress` is called after each iteration.
  std::vector<IterationStats> run(
      int maxIterations, double tolerance,
      const std::function<void(int, const IterationStats&)>& progress = {});

  /// Back to the rest pose with the targets pasted in.
  void resetPose();
  /// Replaces the current positions (#V by 3); the targets are pasted in again.
  void setPositions(const Positions& positions);

  const Positions& positions() const { return positions_; }
  const std::shared_ptr<const System>& system() const { return system_; }
  const Constraints& constraints() const { return constraints_; }
  /// E of the current positions (refits rotations; cached until positions change).
  double energy();

 private:
  void ensureFit();

  const ArapModel& model_;
  LocalStep& local_;
  std::shared_ptr<const System> system_;
  Constraints constraints_;
  Positions positions_;
  Positions rhs_;
  bool fitValid_ = false;  // rhs_ and energy_ belong to positions_
  double energy_ = 0;
  double fitMs_ = 0;
};

}  // namespace arap
