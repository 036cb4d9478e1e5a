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
/// the closed-form cubic does not; three or four sweeps converge in double.
void symmetricEigen(Eigen::Matrix3d a, Eigen::Vector3d& lambda, Eigen::Matrix3d& v) {
  v.setIdentity();
  for (int sweep = 0; sweep < 12; ++sweep) {
    const double off = a(0, 1) * a(0, 1) + a(0, 2) * a(0, 2) + a(1, 2) * a(1, 2);
    const double diag = a(0, 0) * a(0, 0) + a(1, 1) * a(1, 1) + a(2, 2) * a(2, 2);
    if (off <= 1e-32 * diag || off == 0.0) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        const double apq = a(p, q);
        if (apq == 0.0) continue;
        const double theta = (a(q, q) - a(p, p)) / (2.0 * apq);
        const double t =
            (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0);
        const double s = t * c;
        // a ← Jᵀ a J with J the rotation in the (p, q) plane.
        for (int k = 0; k < 3; ++k) {
          const double akp = a(k, p), akq = a(k, q);
          a(k, p) = c * akp - s * akq;
          a(k, q) = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {
          const double apk = a(p, k), aqk = a(q, k);
          a(p, k) = c * apk - s * aqk;
          a(q, k) = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double vkp = v(k, p), vkq = v(k, q);
          v(k, p) = c * vkp - s * vkq;
          v(k, q) = s * vkp + c * vkq;
        }
      }
  }
  lambda = a.diagonal();
}

Eigen::Vector3d anyOrthogonal(const Eigen::Vector3d& u) {
  const Eigen::Vector3d other =
      std::abs(u.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return u.cross(other).normalized();
}

}  // namespace

Eigen::Matrix3d closestRotation(const Eigen::Matrix3d& s) {
  // Right singular vectors V from SᵀS = V Σ² Vᵀ, sorted by decreasing σ, with det V = +1.
  Eigen::Vector3d lambda;
  Eigen::Matrix3d v;
  symmetricEigen(s.transpose() * s, lambda, v);
  int order[3] = {0, 1, 2};
  if (lambda[order[0]] < lambda[order[1]]) std::swap(order[0], order[1]);
  if (lambda[order[1]] < lambda[order[2]]) std::swap(order[1], order[2]);
  if (lambda[order[0]] < lambda[order[1]]) std::swap(order[0], order[1]);
  Eigen::Matrix3d vs;
  for (int k = 0; k < 3; ++k) vs.col(k) = v.col(order[k]);
  if (vs.determinant() < 0) vs.col(2) = -vs.col(2);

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

}  // namespace arap
