#pragma once
// The local step: fit a rotation per vertex to the current positions, then form the right-hand
// side of the global step. CPU and GPU implementations share this interface.
#include <limits>
#include <memory>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "arap/mesh.hpp"
#include "arap/model.hpp"

namespace arap {

/// rotationCount() by 9 (#V, or #E for the elements energy): R row-major (R(r, c) at column
/// 3r + c).
using Rotations = Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor>;

struct FitRequest {
  Positions* rhs = nullptr;        // optional: b_i, #V by 3
  Rotations* rotations = nullptr;  // optional: R_i (model.rotationCount() rows)
  double* energy = nullptr;        // optional: E(current, R(current))
};

class LocalStep {
 public:
  virtual ~LocalStep() = default;
  /// "cpu", "gpu (device name)", ...
  virtual std::string name() const = 0;
  /// Fits R_i to `current` (#V by 3) and writes what `out` asks for.
  ///   spokes:          b_i = Σ_j w_ij/2 (R_i + R_j)(p_i − p_j)
  ///   spokes_and_rims: b_i = Σ_{f∋i} Σ_{j∈f, j≠i} c^f_ij/3 (R_a + R_b + R_c)(p_i − p_j)
  ///   elements:        b_i = Σ_{t∋i} Σ_{j∈t, j≠i} c^t_ij R_t (p_i − p_j), one R_t per element
  /// where p are rest positions and a, b, c the corners of f.
  virtual void fit(const Positions& current, const FitRequest& out) = 0;
  /// The unit round-off of the arithmetic the step computes in (double: 2.2e-16, float:
  /// 1.2e-7). The stopping rule takes fixed-point residuals below it, as a fraction of the
  /// bounding-box diagonal, for noise: a float step cannot settle any closer.
  virtual double precision() const { return std::numeric_limits<double>::epsilon(); }
};

/// The reference implementation, in parallel over vertices: each vertex's covariance, then its
/// closest rotation warm-started from the vertex's rotation of the previous fit
/// (closestRotationNear below, which falls back to the Jacobi-based closestRotation when that
/// guess is far). The model must outlive the step.
std::unique_ptr<LocalStep> makeCpuLocalStep(const ArapModel& model);

/// Closest rotation to a 3×3 covariance S = Σ w e eᵀ' (rest × deformed): with S = U Σ Vᵀ,
/// R = V Uᵀ, flipping the column of U of the smallest singular value when det would be −1.
Eigen::Matrix3d closestRotation(const Eigen::Matrix3d& covariance);
/// The same, warm-started: `basis` is a guess of the right singular vectors V (e.g. from the
/// previous iteration; the identity when there is none) and receives V. Same result, fewer
/// Jacobi sweeps when the guess is close.
Eigen::Matrix3d closestRotation(const Eigen::Matrix3d& covariance, Eigen::Matrix3d& basis);

/// The same, warm-started from a nearby rotation `guess` (a unit quaternion, updated in place):
/// Newton steps on tr(R S) over R = R_guess exp([ω]×), which converge quadratically from a
/// close guess, such as the vertex's rotation of the previous iteration. Falls back to the
/// robust fit above when the guess is far (the Newton model is not concave there) or the
/// covariance is degenerate (rank ≤ 1, or a reflection with two equal small singular values).
/// Returns the rotation; `guess` receives it.
Eigen::Matrix3d closestRotationNear(const Eigen::Matrix3d& covariance, Eigen::Quaterniond& guess);

/// Closest rotation about z to the xy block of S (planar models): the angle maximising
/// tr(R S), θ = atan2(S01 − S10, S00 + S11), as a 3×3 with R(2,2) = 1 and zero z row and column.
/// The same as the 2×2 polar decomposition with its reflection removed (libigl's
/// fit_rotations_planar), in closed form.
Eigen::Matrix3d planarRotation(const Eigen::Matrix3d& covariance);

/// E(current) with rotations refit from `current` (the energy reported beside a result).
double arapEnergy(const ArapModel& model, const Positions& current);

}  // namespace arap
