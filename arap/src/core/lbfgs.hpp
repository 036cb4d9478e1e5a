#pragma once
// Limited-memory BFGS on E(x) = min_R E(x, R), preconditioned by the global step (Liu, Bouaziz
// & Kavan 2017, "Quasi-Newton Methods for Real-Time Simulation of Hyperelastic Materials", use
// the Laplacian as the initial Hessian the same way). The energy's gradient at x is
// 4 L_ff (x − G(x)), with G the local/global map, so with H₀ = (4 L_ff)⁻¹ the first direction is
// the plain step G(x) − x, and the solve it needs is the global step's. Every product the
// two-loop recursion takes of a gradient difference y = 4 L_ff u is an L_ff-form of the
// preconditioned differences u, made from stored products with L_ff: no solve beyond the
// global step's, one sparse product per iteration (the caller's L_ff x).
#include <vector>

#include "arap/system.hpp"

namespace arap::detail {

class Lbfgs {
 public:
  static constexpr int kMaxWindow = 64;
  /// `window` m, clamped to [1, kMaxWindow]: how many (s, y) pairs are kept.
  explicit Lbfgs(int window);

  /// Forgets the history (the problem changed, or a direction failed).
  void reset();
  /// Keeps the pairs but forgets the last recorded iterate, so that no pair is formed across a
  /// change of the map (targets moved): the next record() starts a new pair.
  void keepPairsOnly() { havePrevious_ = false; }
  /// Records the iterate x with p = x − G(x) and their products with L_ff (ax = L_ff x,
  /// ap = L_ff p); the pair from the last recorded iterate joins the history when its
  /// curvature is positive.
  void record(const FreeVectors& x, const FreeVectors& ax, const FreeVectors& p,
              const FreeVectors& ap);
  /// The quasi-Newton direction −H ∇E at the last recorded iterate (with its p): the plain step
  /// −p while the history is empty.
  void direction(const FreeVectors& p, FreeVectors& d) const;
  int pairs() const { return count_; }

 private:
  struct Pair {
    FreeVectors s, u, as, au;  // x_{k+1} − x_k, p_{k+1} − p_k, and their products with L_ff
    double sigma = 0;          // sᵀ L_ff u: (4×) the curvature sᵀy
    double uu = 0;             // uᵀ L_ff u: the initial scale's denominator
  };
  int window_;
  int count_ = 0;
  int next_ = 0;  // the ring slot the next pair goes to
  bool havePrevious_ = false;
  std::vector<Pair> ring_;
  Pair candidate_;               // the newest pair until its curvature is checked
  FreeVectors x_, ax_, p_, ap_;  // the last recorded iterate
};

}  // namespace arap::detail
