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
// iterations (or r_k has reached round-off: 1e-14, or the local step's own precision when that is
// coarser, 1.2e-7 for the GPU's float), never before the third iteration. It reads
// the same for plain and accelerated iterations, so both stop at the same distance from the
// solution.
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
  /// Residuals at or below this count as converged (round-off of the arithmetic; 1e-14 unless
  /// raised, e.g. for a local step in float).
  void setRoundOff(double roundOff) { roundOff_ = roundOff; }
  double tolerance() const { return tolerance_; }
  /// Starts over (the problem changed).
  void reset();
  /// Records one iteration's residual r_k; returns converged().
  bool add(double residual);
  bool converged() const { return converged_; }
  /// r_k / (1 − ρ) for the last iteration (infinite while ρ ≥ 1 or unknown).
  double errorEstimate() const { return estimate_; }
  int iterations() const { return count_; }

 private:
  static constexpr int kRateSpan = 5;
  double tolerance_;
  double roundOff_ = 1e-14;
  std::array<double, kRateSpan + 1> history_{};  // ring of the last residuals
  int count_ = 0;
  int passed_ = 0;  // consecutive iterations under the tolerance
  double estimate_ = 0;
  bool converged_ = false;
};

}  // namespace arap
