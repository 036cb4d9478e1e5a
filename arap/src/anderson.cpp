#include "anderson.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include <Eigen/QR>

namespace arap::detail {

Anderson::Anderson(int window) : window_(std::max(1, window)) {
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
  f_ = g - x;
  if (!havePrevious_) {
    fPrevious_ = f_;
    gPrevious_ = g;
    havePrevious_ = true;
    return false;
  }
  const int slot = next_;
  const auto s = static_cast<std::size_t>(slot);
  dF_[s] = f_ - fPrevious_;
  dG_[s] = g - gPrevious_;
  next_ = (next_ + 1) % window_;
  count_ = std::min(count_ + 1, window_);
  fPrevious_.swap(f_);  // f_k is kept for the next step; f_ becomes scratch
  gPrevious_ = g;
  const FreeVectors& f = fPrevious_;

  // The new column's products with the others, and every column's product with f_k.
  Eigen::VectorXd rhs(count_);
  for (int j = 0; j < count_; ++j) {
    const auto& column = dF_[static_cast<std::size_t>(j)];
    gram_(slot, j) = gram_(j, slot) = dF_[s].cwiseProduct(column).sum();
    rhs[j] = column.cwiseProduct(f).sum();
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
  out = g;
  for (int j = 0; j < count_; ++j) out.noalias() -= theta[j] * dG_[static_cast<std::size_t>(j)];
  return true;
}

}  // namespace arap::detail
