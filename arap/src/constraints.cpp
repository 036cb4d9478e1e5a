#include "arap/constraints.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/Geometry>

namespace arap {

Eigen::Matrix3d RigidTransform::rotation() const {
  const double norm = axis.norm();
  if (degrees == 0.0 || norm == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(degrees * std::numbers::pi / 180.0, axis / norm).toRotationMatrix();
}

Eigen::Vector3d RigidTransform::apply(const Eigen::Vector3d& p) const {
  return rotation() * (p - pivot) + (pivot + translate);  // same rounding as applyTargets
}

std::vector<std::uint8_t> Constraints::constrainedMask(std::size_t vertexCount) const {
  std::vector<std::uint8_t> mask(vertexCount, 0);
  for (auto v : fixed)
    if (v < vertexCount) mask[v] = 1;
  for (const auto& h : handles)
    for (auto v : h.vertices)
      if (v < vertexCount) mask[v] = 1;
  return mask;
}

void Constraints::applyTargets(const Positions& rest, Positions& positions) const {
  for (auto v : fixed) positions.row(v) = rest.row(v);
  for (const auto& h : handles) {
    const Eigen::Matrix3d r = h.transform.rotation();
    const Eigen::Vector3d shift = h.transform.pivot + h.transform.translate;
    for (auto v : h.vertices)
      positions.row(v) =
          (r * (Eigen::Vector3d(rest.row(v)) - h.transform.pivot) + shift).transpose();
  }
}

Result<void> Constraints::validate(std::size_t vertexCount) const {
  auto checkIds = [&](const std::vector<std::uint32_t>& ids,
                      const std::string& what) -> Result<void> {
    for (auto v : ids)
      if (v >= vertexCount)
        return makeError(what + " vertex " + std::to_string(v) + " is out of range (the mesh has " +
                         std::to_string(vertexCount) + " vertices)");
    return {};
  };
  if (auto r = checkIds(fixed, "fixed"); !r) return r;
  for (std::size_t g = 0; g < handles.size(); ++g) {
    const std::string name = "handle " + std::to_string(g);
    if (auto r = checkIds(handles[g].vertices, name); !r) return r;
    const RigidTransform& t = handles[g].transform;
    if (!t.translate.allFinite() || !t.axis.allFinite() || !t.pivot.allFinite() ||
        !std::isfinite(t.degrees))
      return makeError(name + ": transform has a non-finite number");
    if (t.axis.norm() == 0.0) return makeError(name + ": rotation axis is zero");
  }
  return {};
}

}  // namespace arap
