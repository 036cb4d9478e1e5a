#include "arap/constraints.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/Geometry>

namespace arap {

namespace {

// Handle targets and pivots beyond this are refused: squared edge lengths of such a pose, summed
// into the energy, would overflow a double (about 1.8e308).
constexpr double kMaxCoordinate = 1e100;

double largest(const Eigen::Vector3d& v) {
  return v.cwiseAbs().maxCoeff();
}

}  // namespace

Eigen::Matrix3d RigidTransform::rotation() const {
  // Scaled by the largest component before normalising, so that neither [1e200, 1e200, 1e200]
  // (whose norm overflows) nor [1e-170, 0, 0] (whose norm underflows) loses its direction.
  const double scale = largest(axis);
  if (degrees == 0.0 || !(scale > 0.0) || !std::isfinite(scale)) return Eigen::Matrix3d::Identity();
  const Eigen::Vector3d direction = (axis / scale).normalized();
  // Whole turns taken off exactly first: 1e308 degrees times pi would overflow to infinity.
  const double turn = std::fmod(degrees, 360.0);
  return Eigen::AngleAxisd(turn * std::numbers::pi / 180.0, direction).toRotationMatrix();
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
    const std::string field = "handles[" + std::to_string(g) + "]";
    if (!t.translate.allFinite()) return makeError(field + ".translate is not finite");
    if (!t.axis.allFinite()) return makeError(field + ".rotate.axis is not finite");
    if (!t.pivot.allFinite()) return makeError(field + ".rotate.pivot is not finite");
    if (!std::isfinite(t.degrees)) return makeError(field + ".rotate.degrees is not finite");
    if (largest(t.axis) == 0.0) return makeError(field + ".rotate.axis is zero");
    if (largest(t.translate) > kMaxCoordinate)
      return makeError(field + ".translate is too large (a component beyond 1e100)");
    if (largest(t.pivot) > kMaxCoordinate)
      return makeError(field + ".rotate.pivot is too large (a component beyond 1e100)");
  }
  return {};
}

Result<void> Constraints::validateTargets(const Positions& rest) const {
  for (std::size_t g = 0; g < handles.size(); ++g) {
    const RigidTransform& t = handles[g].transform;
    const std::string field = "handles[" + std::to_string(g) + "]";
    const Eigen::Matrix3d r = t.rotation();
    if (!r.allFinite()) return makeError(field + ".rotate gives a non-finite rotation");
    const Eigen::Vector3d shift = t.pivot + t.translate;
    for (auto v : handles[g].vertices) {
      if (static_cast<Eigen::Index>(v) >= rest.rows()) continue;  // validate() names these
      const Eigen::Vector3d target = r * (Eigen::Vector3d(rest.row(v)) - t.pivot) + shift;
      if (target.allFinite() && largest(target) <= kMaxCoordinate) continue;
      // Name the field that moved the vertex that far; the mesh itself when neither did.
      const std::string culprit = largest(t.translate) > kMaxCoordinate / 4 ? ".translate"
                                  : largest(t.pivot) > kMaxCoordinate / 4   ? ".rotate.pivot"
                                                                            : "";
      return makeError(
          field + culprit + " puts vertex " + std::to_string(v) + " at " +
          (target.allFinite() ? "a target too far out (beyond 1e100)" : "a non-finite target"));
    }
  }
  return {};
}

}  // namespace arap
