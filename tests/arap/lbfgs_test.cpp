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

}  // namespace
