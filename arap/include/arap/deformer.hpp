#pragma once
// The deformation loop: local step, then global step, warm-started from the last positions,
// optionally accelerated (Anderson), with the stopping rule of convergence.hpp.
#include <functional>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "arap/constraints.hpp"
#include "arap/convergence.hpp"
#include "arap/local_step.hpp"
#include "arap/model.hpp"
#include "arap/system.hpp"

namespace arap {

namespace detail {
class Anderson;
class Lbfgs;
}  // namespace detail

/// none: plain local/global iterations. anderson: Anderson acceleration of the local/global
/// map (Peng et al. 2018), taken only when it does not raise the energy. lbfgs: L-BFGS on the
/// energy with the global step as its preconditioner and a line search (Liu et al. 2017);
/// sr_arap, which minimises no single energy, takes Anderson's steps instead.
enum class Acceleration { None, Anderson, Lbfgs };
std::optional<Acceleration> parseAcceleration(std::string_view name);
std::string_view toString(Acceleration acceleration);

struct DeformerOptions {
  Acceleration acceleration = Acceleration::Lbfgs;
  int window = 5;                        // Anderson's or L-BFGS's history length m
  double tolerance = kDefaultTolerance;  // see convergence.hpp; ≤ 0: never converged
};

struct IterationStats {
  double energy = 0;    // E after this iteration (rotations fitted to the new positions)
  double localMs = 0;   // local steps (rotation fit + right-hand side), a rejected one included
  double globalMs = 0;  // the solve, with gathering b and scattering x
  double accelMs = 0;   // Anderson's extrapolation
  double ms = 0;        // the whole iteration
  bool accelerated = false;  // the accelerated iterate was taken
  // The accelerated iterate pointed uphill from the current pose (the energy's slope along the
  // step was not negative), so it was refused without paying a local step to judge it.
  bool uphill = false;
  double residual = 0;  // RMS ‖G(x) − x‖ / diagonal at the iterate this iteration started from
};

class Deformer {
 public:
  /// `model` and `local` must outlive the deformer; `local` must have been made for `model`.
  Deformer(const ArapModel& model, LocalStep& local, DeformerOptions options = {});
  ~Deformer();
  Deformer(const Deformer&) = delete;
  Deformer& operator=(const Deformer&) = delete;

  /// Builds and factors a system for the constraints' constrained set (synchronously), then
  /// applies the targets. Fails without changing anything when the system is refused.
  Result<void> setConstraints(const Constraints& constraints, SolverKind kind = SolverKind::Auto);
  /// Installs a system built elsewhere (e.g. on a worker thread) for these constraints.
  void setSystem(std::shared_ptr<const System> system, const Constraints& constraints);
  /// Moves targets without refactoring; the constrained set must equal the system's. The
  /// stopping rule starts over; L-BFGS keeps its curvature pairs once its steps have begun.
  void setTargets(const Constraints& constraints);

  /// Runs one local/global iteration (accelerated when the options say so).
  IterationStats iterate();
  /// Iterates until converged (under options().tolerance, or `tolerance` when given), until the
  /// local step's precision is exhausted (monitor().needsPrecision(): a float step can go no
  /// closer; finish with a double one, as Session does), or until `maxIterations` have run.
  /// `progress` is called after each iteration.
  std::vector<IterationStats> run(
      int maxIterations, std::optional<double> tolerance = std::nullopt,
      const std::function<void(int, const IterationStats&)>& progress = {});
  /// Converged under the stopping rule since the last change of constraints, targets or pose.
  bool converged() const { return monitor_.converged(); }
  const ConvergenceMonitor& monitor() const { return monitor_; }
  /// The curvature pairs L-BFGS holds (0 with another acceleration).
  int lbfgsPairs() const;

  const DeformerOptions& options() const { return options_; }
  /// Changes acceleration, window or tolerance; the acceleration's history starts over.
  void setOptions(const DeformerOptions& options);

  /// Back to the rest pose with the targets pasted in.
  void resetPose();
  /// Replaces the current positions (#V by 3); the targets are pasted in again.
  void setPositions(const Positions& positions);

  const Positions& positions() const { return positions_; }
  const std::shared_ptr<const System>& system() const { return system_; }
  const Constraints& constraints() const { return constraints_; }
  /// E of the current positions (fits rotations; cached until positions change).
  double energy();

 private:
  /// The problem or the pose changed; `keepLbfgsPairs` for a move of targets alone.
  void changed(bool keepLbfgsPairs = false);
  void applyTargets(const Constraints& constraints);      // constraints_ and their targets in
  void ensureFit(double& ms);                             // rhs_ and energy_ for positions_
  void solvePlain(IterationStats& stats);                 // image_ ← G(free_), and the residual
  void moveTo(FreeVectors& free, IterationStats& stats);  // free_ ← free (swapped), fitted
  void scatter(const FreeVectors& free);                  // free rows of positions_ ← free
  void gatherFree();                                      // free_ ← free rows of positions_

  const ArapModel& model_;
  LocalStep& local_;
  DeformerOptions options_;
  std::shared_ptr<const System> system_;
  Constraints constraints_;
  Positions positions_;
  Positions rhs_;
  bool fitValid_ = false;  // rhs_ and energy_ belong to positions_
  double energy_ = 0;
  double diagonal_ = 1;
  FreeVectors free_;                      // free rows of positions_
  FreeVectors constrained_;               // L_fc x_c for the current targets
  FreeVectors b_, image_, extrapolated_;  // scratch: b_f − L_fc x_c, G(x), Anderson's iterate
  FreeVectors step_, proposal_;           // scratch: G(x) − x and Anderson's iterate − x
  std::unique_ptr<detail::Anderson> anderson_;
  std::unique_ptr<detail::Lbfgs> lbfgs_;
  FreeVectors ax_, p_, ap_, direction_;  // L-BFGS: L_ff x, x − G(x), L_ff (x − G(x)), −H∇E
  // sr_arap's residual test of an accelerated iterate, made at the next iteration.
  bool checkPending_ = false;
  double pendingResidual_ = 0;
  FreeVectors pendingImage_;                  // the plain image to fall back to
  FreeVectors previousFree_, previousImage_;  // x_{k−1} and G(x_{k−1}): the plain map's rate
  int sinceChange_ = 0;                       // iterations since the last change
  double firstResidual_ = 0;                  // the residual of the first of them
  bool lbfgsStepping_ = false;  // L-BFGS has stepped since the last change other than targets
  bool carried_ = false;        // its pairs came through a move of targets: no wait to settle
  ConvergenceMonitor monitor_;
};

}  // namespace arap
