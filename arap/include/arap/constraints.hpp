#pragma once
// Which vertices are constrained and where they go: plain data, shared by the CLI, the scenario
// files and the editor's tools.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "arap/mesh.hpp"
#include "arap/result.hpp"

namespace arap {

/// p ↦ R(axis, degrees) (p − pivot) + pivot + translate; right-handed, axis normalised on use.
struct RigidTransform {
  Eigen::Vector3d translate = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double degrees = 0.0;
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();

  Eigen::Matrix3d rotation() const;
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const;
};

struct HandleGroup {
  std::vector<std::uint32_t> vertices;
  RigidTransform transform;
};

struct Constraints {
  std::vector<std::uint32_t> fixed;  // stay at their rest position
  std::vector<HandleGroup> handles;  // move with their group's transform

  /// #V flags, 1 where a vertex is fixed or in a handle.
  std::vector<std::uint8_t> constrainedMask(std::size_t vertexCount) const;
  /// Writes each constrained vertex's target into `positions` (#V by 3); other rows untouched.
  /// A vertex both fixed and in a handle follows the handle; in several handles, the last.
  void applyTargets(const Positions& rest, Positions& positions) const;
  /// Indices in range, finite transforms, non-zero rotation axes, translations and pivots within
  /// ±1e100. Messages name the scenario field ("handles[0].translate is not finite").
  Result<void> validate(std::size_t vertexCount) const;
  /// Every handle vertex's target (from `rest`, #V by 3) finite and within ±1e100, naming the
  /// field that put it out there.
  Result<void> validateTargets(const Positions& rest) const;
};

}  // namespace arap
