// Closest rotation to a 3×3 covariance (the local step of Sorkine & Alexa 2007, §3).
#include <cmath>
#include <utility>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "arap/local_step.hpp"

namespace arap {

namespace {

/// Eigen-decomposition of a symmetric 3×3 matrix by cyclic Jacobi rotations: a = v diag(λ) vᵀ.
/// Jacobi keeps small eigenvalues accurate to working precision relative to the largest, which
/// the closed-form cubic does not. `v` holds the starting basis on entry (a good guess makes
/// vᵀ a v nearly diagonal, so fewer sweeps) and the eigenvectors on return.
void symmetricEigen(const Eigen::Matrix3d& input, Eigen::Vector3d& lambda, Eigen::Matrix3d& v) {
  const Eigen::Matrix3d a = v.transpose() * input * v;
  // The six distinct entries; d are the diagonal, o[k] the entry off the diagonal opposite k:
  // o[0] = a12, o[1] = a02, o[2] = a01.
  double d[3] = {a(0, 0), a(1, 1), a(2, 2)};
  double o[3] = {0.5 * (a(1, 2) + a(2, 1)), 0.5 * (a(0, 2) + a(2, 0)), 0.5 * (a(0, 1) + a(1, 0))};
  const double scale = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  for (int sweep = 0; sweep < 16; ++sweep) {
    // Off-diagonal below 1e-13 of the diagonal: rotations accurate to that, and the energy,
    // quadratic in the rotation error around its minimum, to about 1e-26.
    if (o[0] * o[0] + o[1] * o[1] + o[2] * o[2] <= 1e-26 * scale) break;
    for (int r = 2; r >= 0; --r) {  // planes (0,1), (0,2), (1,2): r is the index left out
      const int p = r == 0 ? 1 : 0, q = r == 2 ? 1 : 2;
      const double apq = o[r];
      if (apq == 0.0) continue;
      // Rotation that zeroes a_pq (the classic formulas: t = tan of the angle, stable form).
      const double theta = (d[q] - d[p]) / (2.0 * apq);
      const double t =
          (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
      const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
      d[p] -= t * apq;
      d[q] += t * apq;
      o[r] = 0.0;
      // The entries a_rp and a_rq; o[q] is a_rp (opposite q), o[p] is a_rq (opposite p).
      const double arp = o[q], arq = o[p];
      o[q] = c * arp - s * arq;
      o[p] = s * arp + c * arq;
      for (int k = 0; k < 3; ++k) {
        const double vkp = v(k, p), vkq = v(k, q);
        v(k, p) = c * vkp - s * vkq;
        v(k, q) = s * vkp + c * vkq;
      }
    }
  }
  lambda = {d[0], d[1], d[2]};
}

Eigen::Vector3d anyOrthogonal(const Eigen::Vector3d& u) {
  const Eigen::Vector3d other =
      std::abs(u.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return u.cross(other).normalized();
}

}  // namespace

Eigen::Matrix3d closestRotation(const Eigen::Matrix3d& s) {
  Eigen::Matrix3d basis = Eigen::Matrix3d::Identity();
  return closestRotation(s, basis);
}

Eigen::Matrix3d closestRotation(const Eigen::Matrix3d& s, Eigen::Matrix3d& basis) {
  // Right singular vectors V from SᵀS = V Σ² Vᵀ, sorted by decreasing σ, with det V = +1.
  Eigen::Vector3d lambda;
  Eigen::Matrix3d v = basis;
  symmetricEigen(s.transpose() * s, lambda, v);
  int order[3] = {0, 1, 2};
  if (lambda[order[0]] < lambda[order[1]]) std::swap(order[0], order[1]);
  if (lambda[order[1]] < lambda[order[2]]) std::swap(order[1], order[2]);
  if (lambda[order[0]] < lambda[order[1]]) std::swap(order[0], order[1]);
  Eigen::Matrix3d vs;
  for (int k = 0; k < 3; ++k) vs.col(k) = v.col(order[k]);
  if (vs.determinant() < 0) vs.col(2) = -vs.col(2);
  basis = vs;

  // U from S V = U Σ by Gram–Schmidt on the two largest directions; u3 = u1 × u2 makes
  // det U = +1, which is the same as flipping the column of U of the smallest singular value
  // when det(V Uᵀ) would be −1. Rank-deficient S (flat or collinear one-rings) stays well
  // defined this way.
  const Eigen::Vector3d a1 = s * vs.col(0);
  const double n1 = a1.norm();
  if (!(n1 > 0)) return Eigen::Matrix3d::Identity();
  Eigen::Matrix3d u;
  u.col(0) = a1 / n1;
  Eigen::Vector3d a2 = s * vs.col(1);
  a2 -= u.col(0).dot(a2) * u.col(0);
  const double n2 = a2.norm();
  u.col(1) = n2 > 1e-12 * n1 ? Eigen::Vector3d(a2 / n2) : anyOrthogonal(u.col(0));
  u.col(2) = u.col(0).cross(u.col(1));
  return vs * u.transpose();
}

Eigen::Matrix3d closestRotationNear(const Eigen::Matrix3d& s, Eigen::Quaterniond& guess) {
  // f(R) = tr(R S). With R = R₀ exp([ω]×) and N = S R₀:
  //   f ≈ tr N + h·ω − ½ ωᵀ H ω,  h = (N₂₃ − N₃₂, N₃₁ − N₁₃, N₁₂ − N₂₁),  H = tr(N) I − sym(N),
  // so the Newton step is ω = H⁻¹ h. H is positive definite near the maximum whenever the two
  // largest singular values of S are not both zero, which covers flat one-rings (rank 2).
  Eigen::Quaterniond q = guess;
  for (int step = 0; step < 6; ++step) {
    const Eigen::Matrix3d r = q.toRotationMatrix();
    const Eigen::Matrix3d n = s * r;
    const double trace = n.trace();
    const Eigen::Vector3d h(n(1, 2) - n(2, 1), n(2, 0) - n(0, 2), n(0, 1) - n(1, 0));
    Eigen::Matrix3d hess = -0.5 * (n + n.transpose());
    hess.diagonal().array() += trace;
    // 3×3 Cholesky by hand: a non-positive pivot means the guess is not in the basin of the
    // maximum (or S is degenerate), so take the robust path.
    const double tol = 1e-9 * std::abs(trace);
    const double l00 = hess(0, 0);
    if (!(l00 > tol)) break;
    const double a = std::sqrt(l00);
    const double l10 = hess(1, 0) / a, l20 = hess(2, 0) / a;
    const double p11 = hess(1, 1) - l10 * l10;
    if (!(p11 > tol)) break;
    const double b = std::sqrt(p11);
    const double l21 = (hess(2, 1) - l20 * l10) / b;
    const double p22 = hess(2, 2) - l20 * l20 - l21 * l21;
    if (!(p22 > tol)) break;
    const double c = std::sqrt(p22);
    // Forward and back substitution for ω.
    const double y0 = h[0] / a, y1 = (h[1] - l10 * y0) / b, y2 = (h[2] - l20 * y0 - l21 * y1) / c;
    const double w2 = y2 / c, w1 = (y1 - l21 * w2) / b, w0 = (y0 - l10 * w1 - l20 * w2) / a;
    const Eigen::Vector3d omega(w0, w1, w2);
    const double angle = omega.norm();
    if (angle > 1.0) break;  // a step this long leaves the region where the model holds
    if (angle > 0) {
      const Eigen::Quaterniond dq(Eigen::AngleAxisd(angle, omega / angle));
      q = (q * dq).normalized();
    }
    // Newton's error after a step is about the square of the step: 1e-9 leaves ~1e-18.
    if (angle < 1e-9) {
      guess = q;
      return q.toRotationMatrix();
    }
  }
  Eigen::Matrix3d basis = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d r = closestRotation(s, basis);
  guess = Eigen::Quaterniond(r);
  return r;
}

}  // namespace arap
