#include "anderson.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include <Eigen/QR>

namespace arap::detail {

Anderson::Anderson(int window) : window_(std::clamp(window, 1, kMaxWindow)) {
  dF_.resize(static_cast<std::size_t>(window_));
  dG_.resize(static_cast<std::size_t>(window_));
  gram_.setZero(window_, window_);
}

void Anderson::reset() {
  count_ = 0;
  next_ = 0;
  havePrevious_ = false;
}

bool Anderson::extrapolate(const FreeVectors& x, const FreeVectors& g, FreeVectors& out) {
  const Eigen::Index size = x.size();
  if (!havePrevious_) {
    fPrevious_ = g - x;
    gPrevious_ = g;
    havePrevious_ = true;
    return false;
  }
  const int slot = next_;
  const auto s = static_cast<std::size_t>(slot);
  next_ = (next_ + 1) % window_;
  count_ = std::min(count_ + 1, window_);
  dF_[s].resize(x.rows(), 3);
  dG_[s].resize(x.rows(), 3);

  // One pass over the vectors: the new residual f_k = g − x and differences, the history's
  // update, and the products the normal equations need (the new column with every column, and
  // every column with f_k), rather than a pass over memory for each.
  const double* columns[kMaxWindow];
  for (int j = 0; j < count_; ++j) columns[j] = dF_[static_cast<std::size_t>(j)].data();
  double withNew[kMaxWindow] = {}, withF[kMaxWindow] = {};
  const double* xs = x.data();
  const double* gs = g.data();
  double* fp = fPrevious_.data();
  double* gp = gPrevious_.data();
  double* df = dF_[s].data();
  double* dg = dG_[s].data();
  for (Eigen::Index i = 0; i < size; ++i) {
    const double f = gs[i] - xs[i];
    const double d = f - fp[i];
    df[i] = d;
    dg[i] = gs[i] - gp[i];
    fp[i] = f;
    gp[i] = gs[i];
    for (int j = 0; j < count_; ++j) {
      const double c = columns[j][i];  // the new column's entry is d, written above
      withNew[j] += d * c;
      withF[j] += c * f;
    }
  }
  Eigen::VectorXd rhs(count_);
  for (int j = 0; j < count_; ++j) {
    gram_(slot, j) = gram_(j, slot) = withNew[j];
    rhs[j] = withF[j];
  }
  // Normal equations on columns scaled to unit norm, with a little Tikhonov regularisation:
  // near convergence consecutive differences are nearly parallel and the plain system would be
  // singular to working precision.
  Eigen::VectorXd scale(count_);
  for (int j = 0; j < count_; ++j) scale[j] = gram_(j, j) > 0 ? 1.0 / std::sqrt(gram_(j, j)) : 0.0;
  Eigen::MatrixXd a = scale.asDiagonal() * gram_.topLeftCorner(count_, count_) * scale.asDiagonal();
  a.diagonal().array() += 1e-10;
  const Eigen::VectorXd theta =
      scale.asDiagonal() * a.colPivHouseholderQr().solve(Eigen::VectorXd(scale.asDiagonal() * rhs));
  if (!theta.allFinite()) {
    reset();
    return false;
  }
  // x_{k+1} = g − ΔG θ, in one pass.
  out.resize(x.rows(), 3);
  const double* images[kMaxWindow];
  for (int j = 0; j < count_; ++j) images[j] = dG_[static_cast<std::size_t>(j)].data();
  double* o = out.data();
  for (Eigen::Index i = 0; i < size; ++i) {
    double v = gs[i];
    for (int j = 0; j < count_; ++j) v -= theta[j] * images[j][i];
    o[i] = v;
  }
  return true;
}

}  // namespace arap::detail
