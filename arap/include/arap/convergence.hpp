#pragma once
// When an ARAP solve counts as converged: the stopping rule shared by `arap deform`, the
// benchmarks and the editor's solving session.
//
// Each iteration measures the fixed-point residual r_k = RMS_i ‖G(x_k)_i − x_k,i‖ / D over the
// free vertices, where G is one plain local/global step and D the rest pose's bounding-box
// diagonal. Plain ARAP iterations contract slowly (a rate ρ of 0.98–0.999 is common), so a
// small step does not mean a small error: the distance to the fixed point is about
// r_k / (1 − ρ). The rule estimates ρ from the residuals of the last five iterations,
// ρ = (r_k / r_{k−5})^{1/5}, and stops when r_k / (1 − ρ) ≤ tolerance on two consecutive
// iterations, or when r_k has reached double round-off (1e-14). An accelerated sequence's
// residuals fall faster than its distance to the fixed point, which the plain map's slow modes
// set: so ρ is taken no lower than the largest of the plain map's contractions along the last
// five steps, ‖G(x_k) − G(x_{k−1})‖ / ‖x_k − x_{k−1}‖ (the deformer has both images; for plain
// steps they are the residuals' ratios; one of 1 or more, no contraction along that step, is
// left out). With the residuals' rate alone an Anderson run at 1e-8 stopped 1.5e-7 of the
// diagonal from the fixed point on a 6.4k-vertex tube, 2e-8 on a 3k one (a geometric mean of the
// plain rates instead of their largest still left 3.9e-8 on the 3k tube). Only iterations since the
// last change of targets, constraints, pose or options count, and no run stops before its tenth:
// the first iterations after a change decay fast (the pose was near the old solution) and a rate
// judged on them is that of modes already gone, not of the slow (bending) ones that follow. A
// rule that judged after three iterations stopped the editor three iterations after a drag,
// 2e-2 of the diagonal from the result.
// It reads the same for plain and accelerated iterations, so both stop at the same distance
// from the solution.
//
// A local step in float (the GPU's) cannot bring r_k below its own noise, about its unit
// round-off 1.2e-7, which lies far above what the tolerance asks for when ρ is near 1. The
// monitor says so (needsPrecision()) once r_k is within kPrecisionMargin of that floor, or has
// stopped falling near it, without the tolerance being met; the owner then finishes in double
// (Session hands the solve to its CPU step), so every backend converges to the same pose.
#include <array>
#include <cstddef>

namespace arap {

/// The default tolerance: estimated RMS distance to the converged pose, as a fraction of the
/// bounding-box diagonal.
inline constexpr double kDefaultTolerance = 1e-8;

class ConvergenceMonitor {
 public:
  /// `tolerance` ≤ 0 never reports convergence.
  explicit ConvergenceMonitor(double tolerance = kDefaultTolerance) : tolerance_(tolerance) {}

  void setTolerance(double tolerance) { tolerance_ = tolerance; }
  /// The unit round-off of the local step's arithmetic (LocalStep::precision()): residuals near
  /// it are noise. At double precision residuals at or below 1e-14 count as converged; a
  /// coarser one makes needsPrecision() report when the solve reaches it.
  void setPrecision(double precision) { precision_ = precision; }
  double tolerance() const { return tolerance_; }
  /// Starts over (the problem changed).
  void reset();
  /// Records one iteration's residual r_k and, where known (≥ 0), the plain map's contraction
  /// along the step that led to it, ‖G(x_k) − G(x_{k−1})‖ / ‖x_k − x_{k−1}‖; returns
  /// converged().
  bool add(double residual, double plainRate = -1);
  bool converged() const { return converged_; }
  /// The residual has reached the local step's noise (within kPrecisionMargin of
  /// setPrecision()'s round-off, or stopped falling within kStallMargin of it) while the
  /// tolerance is not met: only a step in higher precision can go on. Never true for a double
  /// step.
  bool needsPrecision() const { return needsPrecision_; }
  /// r_k / (1 − ρ) for the last iteration (infinite while ρ ≥ 1 or unknown).
  double errorEstimate() const { return estimate_; }
  int iterations() const { return count_; }

 private:
  static constexpr int kRateSpan = 5;
  // No verdict before this many iterations since the last reset, so that the rate judged is
  // that of iterations after the first kRateSpan (those after a change decay fast).
  static constexpr int kMinIterations = 2 * kRateSpan;
  static constexpr double kRoundOff = 1e-14;      // double's floor for r_k
  static constexpr double kPrecisionMargin = 10;  // r_k ≤ 10 × a coarse step's round-off
  static constexpr double kStallMargin = 1000;    // or ρ ≥ 1 with r_k ≤ 1000 × it
  double tolerance_;
  double precision_ = 2.220446049250313e-16;
  std::array<double, kRateSpan + 1> history_{};  // ring of the last residuals
  std::array<double, kRateSpan> plainRates_{};   // ring of the last plain-map rates below 1
  int count_ = 0;
  int plainCount_ = 0;  // plain-map rates recorded since the last reset
  int passed_ = 0;      // consecutive iterations under the tolerance
  double estimate_ = 0;
  bool converged_ = false;
  bool needsPrecision_ = false;
};

}  // namespace arap
