#pragma once
// Anderson acceleration of a fixed-point iteration x ← G(x) (Walker & Ni 2011; used for ARAP's
// local/global map by Peng et al. 2018, "Anderson Acceleration for Geometry Optimization and
// Physics Simulation"). From the last m+1 pairs (x_j, G(x_j)) it takes the combination of the
// G(x_j) whose residuals f_j = G(x_j) − x_j combine to the least norm:
//   θ = argmin ‖f_k − ΔF θ‖,  x_{k+1} = G(x_k) − ΔG θ,
// with ΔF, ΔG the differences of consecutive residuals and images. The caller decides whether
// to take x_{k+1} (the deformer keeps it only when the energy did not rise).
#include <vector>

#include <Eigen/Core>

#include "arap/system.hpp"

namespace arap::detail {

class Anderson {
 public:
  static constexpr int kMaxWindow = 64;
  /// `window` m, clamped to [1, kMaxWindow]: how many differences are kept.
  explicit Anderson(int window);

  /// Forgets the history (the map changed: new constraints or targets).
  void reset();
  /// Records the pair (x, g = G(x)). Returns false while there is no history yet; otherwise
  /// writes the extrapolated iterate into `out` and returns true.
  bool extrapolate(const FreeVectors& x, const FreeVectors& g, FreeVectors& out);

  int window() const { return window_; }

 private:
  int window_;
  int count_ = 0;  // valid columns in the ring
  int next_ = 0;   // the ring slot the next difference goes to
  bool havePrevious_ = false;
  std::vector<FreeVectors> dF_, dG_;  // ring of differences
  FreeVectors fPrevious_, gPrevious_;
  Eigen::MatrixXd gram_;  // window × window: ΔF_iᵀ ΔF_j
};

}  // namespace arap::detail
