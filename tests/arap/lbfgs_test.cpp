// The L-BFGS direction, apart from the deformer: it works in the metric of L_ff (every product
// of a gradient difference is taken from stored products with L_ff), so check the secant
// condition and the first direction with an explicit symmetric positive definite matrix.
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "../../arap/src/core/lbfgs.hpp"

namespace {

using arap::FreeVectors;

FreeVectors apply(const Eigen::MatrixXd& a, const FreeVectors& v) {
  return a * v;  // L_ff acts on each coordinate column alike
}

FreeVectors random(Eigen::Index rows, std::mt19937& rng) {
  std::normal_distribution<double> n;
  FreeVectors v(rows, 3);
  for (Eigen::Index i = 0; i < v.size(); ++i) v.data()[i] = n(rng);
  return v;
}

TEST(Lbfgs, TheFirstDirectionIsThePlainStep) {
  std::mt19937 rng(1);
  const Eigen::Index n = 7;
  Eigen::MatrixXd a = Eigen::MatrixXd::Random(n, n);
  a = a * a.transpose() + n * Eigen::MatrixXd::Identity(n, n);
  arap::detail::Lbfgs lbfgs(5);
  const FreeVectors x = random(n, rng), p = random(n, rng);
  lbfgs.record(x, apply(a, x), p, apply(a, p));
  EXPECT_EQ(lbfgs.pairs(), 0);
  FreeVectors d;
  lbfgs.direction(p, d);
  EXPECT_LT((d + p).norm(), 1e-14 * p.norm());  // −p: G(x) − x
}

// H y = s for the newest pair: with y = 4 L_ff u, the direction −H (4 L_ff p) at p = u is −s.
// A mistake in any of the stored products (L s, L u) or in the pairs' order breaks it.
TEST(Lbfgs, TheNewestPairSatisfiesTheSecantCondition) {
  std::mt19937 rng(2);
  const Eigen::Index n = 9;
  Eigen::MatrixXd a = Eigen::MatrixXd::Random(n, n);
  a = a * a.transpose() + n * Eigen::MatrixXd::Identity(n, n);
  // A quadratic's preconditioned gradient p = L⁻¹ (H x − b), H symmetric positive definite and
  // different from L, so every pair has positive curvature.
  Eigen::MatrixXd h = Eigen::MatrixXd::Random(n, n);
  h = h * h.transpose() + Eigen::MatrixXd::Identity(n, n);
  const FreeVectors b = random(n, rng);
  const Eigen::LLT<Eigen::MatrixXd> l(a);
  for (int window : {1, 3, 8}) {
    arap::detail::Lbfgs lbfgs(window);
    std::vector<FreeVectors> xs, ps;
    FreeVectors x = random(n, rng);
    for (int k = 0; k < 6; ++k) {
      const FreeVectors p = l.solve(FreeVectors(h * x - b));
      lbfgs.record(x, apply(a, x), p, apply(a, p));
      xs.push_back(x);
      ps.push_back(p);
      x = x + 0.3 * random(n, rng);
    }
    EXPECT_EQ(lbfgs.pairs(), std::min(window, 5));
    const FreeVectors s = xs[5] - xs[4], u = ps[5] - ps[4];
    FreeVectors d;
    lbfgs.direction(u, d);
    EXPECT_LT((d + s).norm(), 1e-9 * s.norm()) << "window " << window;
  }
}

// A quadratic's iterates for the tests below: x_k, and p_k = L⁻¹ (H x_k − b).
struct Quadratic {
  Eigen::MatrixXd a, h;
  FreeVectors b;
  std::vector<FreeVectors> xs, ps;
};

Quadratic quadratic(Eigen::Index n, int iterates, std::mt19937& rng) {
  Quadratic q;
  q.a = Eigen::MatrixXd::Random(n, n);
  q.a = q.a * q.a.transpose() + n * Eigen::MatrixXd::Identity(n, n);
  q.h = Eigen::MatrixXd::Random(n, n);
  q.h = q.h * q.h.transpose() + Eigen::MatrixXd::Identity(n, n);
  q.b = random(n, rng);
  const Eigen::LLT<Eigen::MatrixXd> l(q.a);
  FreeVectors x = random(n, rng);
  for (int k = 0; k < iterates; ++k) {
    q.xs.push_back(x);
    q.ps.push_back(l.solve(FreeVectors(q.h * x - q.b)));
    x = x + 0.3 * random(n, rng);
  }
  return q;
}

// A pair without positive curvature is left out, and the history it would have replaced (with
// a full window, the oldest pair) stays as it was.
TEST(Lbfgs, APairWithoutCurvatureLeavesTheHistoryAsItWas) {
  std::mt19937 rng(3);
  const Eigen::Index n = 8;
  const Quadratic q = quadratic(n, 3, rng);
  arap::detail::Lbfgs kept(2), refused(2);
  for (int k = 0; k < 3; ++k) {
    kept.record(q.xs[k], apply(q.a, q.xs[k]), q.ps[k], apply(q.a, q.ps[k]));
    refused.record(q.xs[k], apply(q.a, q.xs[k]), q.ps[k], apply(q.a, q.ps[k]));
  }
  ASSERT_EQ(refused.pairs(), 2);
  // u = −s: sᵀ L u = −sᵀ L s < 0.
  const FreeVectors x = q.xs[2] + random(n, rng);
  const FreeVectors p = q.ps[2] - (x - q.xs[2]);
  refused.record(x, apply(q.a, x), p, apply(q.a, p));
  EXPECT_EQ(refused.pairs(), 2);
  const FreeVectors g = random(n, rng);
  FreeVectors expected, d;
  kept.direction(g, expected);
  refused.direction(g, d);
  EXPECT_LT((d - expected).norm(), 1e-12 * expected.norm());
}

// The passes over the history run in chunks on the pool once the vectors are long. The same
// small problem repeated in independent blocks has the same α, β and scale (every product is
// the blocks' sum, every ratio the same), so each block of the long direction must be the short
// one; 4,000 blocks of 9 rows are 108,000 doubles, several chunks.
TEST(Lbfgs, ChunkedPassesGiveTheDirectionOfOneBlock) {
  std::mt19937 rng(4);
  const Eigen::Index n = 9, blocks = 4000;
  const Quadratic q = quadratic(n, 6, rng);
  auto tile = [&](const FreeVectors& v) {
    FreeVectors out(n * blocks, 3);
    for (Eigen::Index k = 0; k < blocks; ++k) out.middleRows(k * n, n) = v;
    return out;
  };
  arap::detail::Lbfgs small(4), large(4);
  for (int k = 0; k < 6; ++k) {
    const FreeVectors ax = apply(q.a, q.xs[k]), ap = apply(q.a, q.ps[k]);
    small.record(q.xs[k], ax, q.ps[k], ap);
    large.record(tile(q.xs[k]), tile(ax), tile(q.ps[k]), tile(ap));
  }
  ASSERT_EQ(large.pairs(), 4);
  const FreeVectors g = random(n, rng);
  FreeVectors expected, d;
  small.direction(g, expected);
  large.direction(tile(g), d);
  EXPECT_LT((d - tile(expected)).norm(), 1e-10 * std::sqrt(double(blocks)) * expected.norm());
}

}  // namespace
