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

Eigen::Matrix3d planarRotation(const Eigen::Matrix3d& s) {
  // tr(R S) = cos θ (S00 + S11) + sin θ (S01 − S10) for R the rotation by θ about z.
  const double a = s(0, 0) + s(1, 1), b = s(0, 1) - s(1, 0);
  const double r = std::hypot(a, b);
  Eigen::Matrix3d out = Eigen::Matrix3d::Identity();
  if (!(r > 0)) return out;  // no preferred angle: keep the identity
  const double c = a / r, sn = b / r;
  out(0, 0) = c, out(0, 1) = -sn, out(1, 0) = sn, out(1, 1) = c;
  return out;
}

Eigen::Matrix3d closestRotationNear(const Eigen::Matrix3d& s, Eigen::Quaterniond& guess) {
  // f(R) = tr(R S). With R = R₀ exp([ω]×) and N = S R₀:
  //   f ≈ tr N + h·ω − ½ ωᵀ H ω,  h = (N₂₃ − N₃₂, N₃₁ − N₁₃, N₁₂ − N₂₁),  H = tr(N) I − sym(N),
  // so the Newton step is ω = H⁻¹ h. H is positive definite near the maximum whenever the two
  // largest singular values of S are not both zero, which covers flat one-rings (rank 2). The
  // step is applied as q ← normalize(q (1, ω/2)), a retraction that agrees with exp to first
  // order, which keeps Newton's quadratic convergence without trigonometric functions. Written
  // on scalars: this runs once per vertex per iteration.
  double w = guess.w(), x = guess.x(), y = guess.y(), z = guess.z();
  Eigen::Matrix3d r;
  for (int step = 0; step < 8; ++step) {
    // R from the unit quaternion.
    const double xx = x * x, yy = y * y, zz = z * z, xy = x * y, xz = x * z, yz = y * z;
    const double wx = w * x, wy = w * y, wz = w * z;
    r << 1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy),  //
        2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx),   //
        2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy);
    const Eigen::Matrix3d n = s * r;
    const double trace = n.trace();
    const double h0 = n(1, 2) - n(2, 1), h1 = n(2, 0) - n(0, 2), h2 = n(0, 1) - n(1, 0);
    const double a00 = trace - n(0, 0), a11 = trace - n(1, 1), a22 = trace - n(2, 2);
    const double a01 = -0.5 * (n(0, 1) + n(1, 0)), a02 = -0.5 * (n(0, 2) + n(2, 0)),
                 a12 = -0.5 * (n(1, 2) + n(2, 1));
    // Positive definite by Sylvester's criterion, with a margin for round-off; otherwise the
    // guess is outside the basin of the maximum (or S is degenerate): take the robust path.
    // Checked before the gradient: a zero gradient is also found at the saddles and the minimum
    // (from the identity on a mirrored pose, say), and only the maximum has a definite H.
    const double c00 = a11 * a22 - a12 * a12, c01 = a02 * a12 - a01 * a22,
                 c02 = a01 * a12 - a02 * a11;
    const double det = a00 * c00 + a01 * c01 + a02 * c02;
    const double tol = 1e-9 * trace;
    if (!(trace > 0) || !(a00 > tol) || !(a00 * a11 - a01 * a01 > tol * tol) ||
        !(det > tol * tol * tol))
      break;
    // The gradient is the skew part of N: at the maximum N is symmetric. Under 1e-12 of tr N
    // the last step (quadratic convergence) has already taken the rotation to round-off.
    if (h0 * h0 + h1 * h1 + h2 * h2 <= 1e-24 * trace * trace) {
      guess = Eigen::Quaterniond(w, x, y, z);
      return r;
    }
    const double c11 = a00 * a22 - a02 * a02, c12 = a01 * a02 - a00 * a12,
                 c22 = a00 * a11 - a01 * a01;
    const double inv = 1.0 / det;
    const double o0 = inv * (c00 * h0 + c01 * h1 + c02 * h2);
    const double o1 = inv * (c01 * h0 + c11 * h1 + c12 * h2);
    const double o2 = inv * (c02 * h0 + c12 * h1 + c22 * h2);
    const double length2 = o0 * o0 + o1 * o1 + o2 * o2;
    if (length2 > 1.0) break;  // too long a step for the model to hold
    // q ← q ⊗ (1, ω/2), then normalised.
    const double hx = 0.5 * o0, hy = 0.5 * o1, hz = 0.5 * o2;
    const double nw = w - x * hx - y * hy - z * hz;
    const double nx = x + w * hx + y * hz - z * hy;
    const double ny = y + w * hy + z * hx - x * hz;
    const double nz = z + w * hz + x * hy - y * hx;
    const double scale = 1.0 / std::sqrt(nw * nw + nx * nx + ny * ny + nz * nz);
    w = nw * scale, x = nx * scale, y = ny * scale, z = nz * scale;
    // Quadratic convergence: after a step of length |ω| the error is about |ω|², scaled by
    // how far H is from a multiple of the identity (det H / (tr H / 3)³ is 1 for a round
    // one-ring and small for a nearly collinear one). A step under 1e-7 leaves an error under
    // 1e-14, below the gradient test's, so return without paying for one more evaluation just
    // to pass that test (it saves one of the usual two or three per vertex and iteration).
    const double traceH = a00 + a11 + a22;
    if (length2 <= 1e-14 * (27.0 * det / (traceH * traceH * traceH))) {
      guess = Eigen::Quaterniond(w, x, y, z);
      return guess.toRotationMatrix();
    }
  }
  Eigen::Matrix3d basis = Eigen::Matrix3d::Identity();
  r = closestRotation(s, basis);
  guess = Eigen::Quaterniond(r);
  return r;
}

}  // namespace arap
