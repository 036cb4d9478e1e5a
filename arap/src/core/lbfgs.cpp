#include "lbfgs.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <utility>

#include "parallel.hpp"

namespace arap::detail {

namespace {

// The passes over the history read and write vectors of 3 n_f doubles (3 MB each at 134k
// vertices) and are bound by memory bandwidth: each is one fused loop over the flat arrays, on
// the local step's pool. A sum is taken per fixed chunk and the chunks' sums are added in
// order, so the result does not depend on how many threads ran it.
constexpr std::int64_t kChunk = 1 << 14;

template <int K, class Body>
std::array<double, K> sumChunks(std::int64_t size, const Body& body) {
  const std::int64_t chunks = (size + kChunk - 1) / kChunk;
  std::array<double, K> total{};
  if (chunks <= 1) {
    body(0, size, total);
    return total;
  }
  std::vector<std::array<double, K>> partial(static_cast<std::size_t>(chunks));
  ThreadPool::shared().forChunks(chunks, 1, [&](std::int64_t begin, std::int64_t end, unsigned) {
    for (std::int64_t c = begin; c < end; ++c) {
      auto& sum = partial[static_cast<std::size_t>(c)];
      sum.fill(0);
      body(c * kChunk, std::min(size, (c + 1) * kChunk), sum);
    }
  });
  for (const auto& sum : partial)
    for (int k = 0; k < K; ++k)
      total[static_cast<std::size_t>(k)] += sum[static_cast<std::size_t>(k)];
  return total;
}

void resize(FreeVectors& v, Eigen::Index rows) {
  if (v.rows() != rows) v.resize(rows, 3);
}

// The kernels of the passes, on [begin, end) of the flat arrays. Their arguments are restrict
// pointers and their sums local, in four lanes added at the end: through the lambdas' captured
// references the compiler had to assume that every store might change the coefficients and
// the sum, and a pass ran ten times slower than Eigen's expressions.

// d = c d + a v, returning withᵀ d (with may be null).
double update(double* __restrict d, const double* __restrict v, double c, double a,
              const double* __restrict with, std::int64_t begin, std::int64_t end) {
  double lane[4] = {0, 0, 0, 0};
  std::int64_t i = begin;
  if (with) {
    for (; i + 4 <= end; i += 4)
      for (int j = 0; j < 4; ++j) {
        d[i + j] = c * d[i + j] + a * v[i + j];
        lane[j] += with[i + j] * d[i + j];
      }
  } else {
    for (; i + 4 <= end; i += 4)
      for (int j = 0; j < 4; ++j) d[i + j] = c * d[i + j] + a * v[i + j];
  }
  for (; i < end; ++i) {
    d[i] = c * d[i] + a * v[i];
    if (with) lane[0] += with[i] * d[i];
  }
  return (lane[0] + lane[1]) + (lane[2] + lane[3]);
}

// d = p + a v, returning withᵀ d.
double combine(double* __restrict d, const double* __restrict p, double a,
               const double* __restrict v, const double* __restrict with, std::int64_t begin,
               std::int64_t end) {
  double lane[4] = {0, 0, 0, 0};
  std::int64_t i = begin;
  for (; i + 4 <= end; i += 4)
    for (int j = 0; j < 4; ++j) {
      d[i + j] = p[i + j] + a * v[i + j];
      lane[j] += with[i + j] * d[i + j];
    }
  for (; i < end; ++i) {
    d[i] = p[i] + a * v[i];
    lane[0] += with[i] * d[i];
  }
  return (lane[0] + lane[1]) + (lane[2] + lane[3]);
}

double dot(const double* __restrict a, const double* __restrict b, std::int64_t begin,
           std::int64_t end) {
  double lane[4] = {0, 0, 0, 0};
  std::int64_t i = begin;
  for (; i + 4 <= end; i += 4)
    for (int j = 0; j < 4; ++j) lane[j] += a[i + j] * b[i + j];
  for (; i < end; ++i) lane[0] += a[i] * b[i];
  return (lane[0] + lane[1]) + (lane[2] + lane[3]);
}

// new − old into diff, and old = new.
void advance(double* __restrict diff, double* __restrict old, const double* __restrict now,
             std::int64_t begin, std::int64_t end) {
  for (std::int64_t i = begin; i < end; ++i) {
    diff[i] = now[i] - old[i];
    old[i] = now[i];
  }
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
  const Eigen::Index rows = x.rows();
  const bool pair = havePrevious_ && x_.rows() == rows;
  if (!pair) {
    x_ = x;
    ax_ = ax;
    p_ = p;
    ap_ = ap;
    havePrevious_ = true;
    return;
  }
  // The new pair goes into a spare slot, which joins the ring only when its curvature is
  // positive: the pair it would replace stays in the history otherwise.
  Pair& c = candidate_;
  resize(c.s, rows);
  resize(c.u, rows);
  resize(c.as, rows);
  resize(c.au, rows);
  const std::int64_t size = x.size();
  // s, u, L s, L u, the last iterate replaced by this one; then sᵀ L u, sᵀ L s and uᵀ L u.
  const auto sums =
      sumChunks<3>(size, [&](std::int64_t begin, std::int64_t end, std::array<double, 3>& sum) {
        advance(c.s.data(), x_.data(), x.data(), begin, end);
        advance(c.u.data(), p_.data(), p.data(), begin, end);
        advance(c.as.data(), ax_.data(), ax.data(), begin, end);
        advance(c.au.data(), ap_.data(), ap.data(), begin, end);
        sum[0] += dot(c.s.data(), c.au.data(), begin, end);
        sum[1] += dot(c.s.data(), c.as.data(), begin, end);
        sum[2] += dot(c.u.data(), c.au.data(), begin, end);
      });
  c.sigma = sums[0];
  c.uu = sums[2];
  // Positive curvature keeps H positive definite; the energy is not convex, so a pair
  // without it is left out.
  const double scale = std::sqrt(std::max(0.0, sums[1] * sums[2]));
  if (std::isfinite(c.sigma) && c.sigma > 1e-12 * scale) {
    std::swap(ring_[static_cast<std::size_t>(next_)], candidate_);
    next_ = (next_ + 1) % window_;
    count_ = std::min(count_ + 1, window_);
  }
}

void Lbfgs::direction(const FreeVectors& p, FreeVectors& d) const {
  // The two-loop recursion with q = ∇E = 4 L_ff q̃ carried as q̃ (so H₀ q = q̃), and every
  // sᵀq, yᵀr as an L_ff-form: α = (L s)ᵀ q̃ / σ, β = (L u)ᵀ r / σ. Each pass updates d with one
  // pair and takes the product the next pair needs: 2m + 1 passes in all.
  assert(&p != &d);
  resize(d, p.rows());
  if (count_ == 0) {
    d = -p;
    return;
  }
  const std::int64_t size = p.size();
  const double* pp = p.data();
  double* pd = d.data();
  auto pairAt = [&](int k) -> const Pair& {  // k = 0: the newest
    return ring_[static_cast<std::size_t>((next_ - 1 - k + window_) % window_)];
  };
  auto pass = [&](auto&& kernel) {
    return sumChunks<1>(size, [&](std::int64_t begin, std::int64_t end,
                                  std::array<double, 1>& sum) { sum[0] += kernel(begin, end); })[0];
  };
  double alpha[kMaxWindow];
  alpha[0] =
      pass([&](std::int64_t b, std::int64_t e) { return dot(pairAt(0).as.data(), pp, b, e); }) /
      pairAt(0).sigma;
  // First loop, newest to oldest: d ← d − α_k u_k (d = p at first), then α_{k+1} =
  // (L s_{k+1})ᵀ d / σ_{k+1}; after the oldest, (L u)ᵀ d for the second loop's first β.
  double next = 0;
  for (int k = 0; k < count_; ++k) {
    const double* u = pairAt(k).u.data();
    const bool last = k + 1 == count_;
    const double* with = last ? pairAt(k).au.data() : pairAt(k + 1).as.data();
    const double a = -alpha[k];
    next = pass([&](std::int64_t b, std::int64_t e) {
      return k == 0 ? combine(pd, pp, a, u, with, b, e) : update(pd, u, 1.0, a, with, b, e);
    });
    if (!last) alpha[k + 1] = next / pairAt(k + 1).sigma;
  }
  // H₀ scaled by sᵀy / yᵀy of the newest pair (Nocedal & Wright, eq. 7.20), here
  // σ / uᵀL_ff u: the energy is softer than L_ff along bending, and the scale says by how much.
  // The scale is applied in the second loop's first pass; its β is taken of the scaled d.
  double gamma = 1;
  if (pairAt(0).uu > 0) gamma = pairAt(0).sigma / pairAt(0).uu;
  // Second loop, oldest to newest: d ← d + (α_k − β_k) s_k, with β_k = (L u_k)ᵀ d / σ_k taken
  // in the pass before; the last pass also negates d.
  double dotAu = gamma * next;
  for (int k = count_ - 1; k >= 0; --k) {
    const Pair& pair = pairAt(k);
    const double c = k == count_ - 1 ? gamma : 1.0;
    const double step = alpha[k] - dotAu / pair.sigma;
    const double sign = k == 0 ? -1.0 : 1.0;
    const double* s = pair.s.data();
    const double* with = k == 0 ? nullptr : pairAt(k - 1).au.data();
    dotAu = pass([&](std::int64_t b, std::int64_t e) {
      return update(pd, s, sign * c, sign * step, with, b, e);
    });
  }
}

}  // namespace arap::detail
