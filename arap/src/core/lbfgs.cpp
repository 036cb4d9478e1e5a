#include "lbfgs.hpp"

#include <algorithm>
#include <cmath>

namespace arap::detail {

namespace {

double dot(const FreeVectors& a, const FreeVectors& b) {
  return (a.array() * b.array()).sum();
}

}  // namespace

Lbfgs::Lbfgs(int window) : window_(std::clamp(window, 1, kMaxWindow)) {
  ring_.resize(static_cast<std::size_t>(window_));
}

void Lbfgs::reset() {
  count_ = 0;
  next_ = 0;
  havePrevious_ = false;
}

void Lbfgs::record(const FreeVectors& x, const FreeVectors& ax, const FreeVectors& p,
                   const FreeVectors& ap) {
  if (havePrevious_ && x_.rows() == x.rows()) {
    Pair& pair = ring_[static_cast<std::size_t>(next_)];
    pair.s = x - x_;
    pair.u = p - p_;
    pair.as = ax - ax_;
    pair.au = ap - ap_;
    pair.sigma = dot(pair.s, pair.au);
    // Positive curvature keeps H positive definite; the energy is not convex, so a pair
    // without it is left out.
    const double scale = std::sqrt(std::max(0.0, dot(pair.s, pair.as) * dot(pair.u, pair.au)));
    if (std::isfinite(pair.sigma) && pair.sigma > 1e-12 * scale) {
      next_ = (next_ + 1) % window_;
      count_ = std::min(count_ + 1, window_);
    }
  }
  x_ = x;
  ax_ = ax;
  p_ = p;
  ap_ = ap;
  havePrevious_ = true;
}

void Lbfgs::direction(const FreeVectors& p, FreeVectors& d) const {
  // The two-loop recursion with q = ∇E = 4 L_ff q̃ carried as q̃ (so H₀ q = q̃), and every
  // sᵀq, yᵀr as an L_ff-form: α = (L s)ᵀ q̃ / σ, β = (L u)ᵀ r / σ.
  d = p;
  double alpha[kMaxWindow];
  for (int k = 0; k < count_; ++k) {
    const int slot = (next_ - 1 - k + window_) % window_;
    const Pair& pair = ring_[static_cast<std::size_t>(slot)];
    alpha[k] = dot(pair.as, d) / pair.sigma;
    d -= alpha[k] * pair.u;
  }
  // H₀ scaled by sᵀy / yᵀy of the newest pair (Nocedal & Wright, eq. 7.20), here
  // σ / uᵀL_ff u: the energy is softer than L_ff along bending, and the scale says by how much.
  if (count_ > 0) {
    const Pair& newest = ring_[static_cast<std::size_t>((next_ - 1 + window_) % window_)];
    const double uu = dot(newest.u, newest.au);
    if (uu > 0) d *= newest.sigma / uu;
  }
  for (int k = count_ - 1; k >= 0; --k) {
    const int slot = (next_ - 1 - k + window_) % window_;
    const Pair& pair = ring_[static_cast<std::size_t>(slot)];
    const double beta = dot(pair.au, d) / pair.sigma;
    d += (alpha[k] - beta) * pair.s;
  }
  d = -d;
}

}  // namespace arap::detail
