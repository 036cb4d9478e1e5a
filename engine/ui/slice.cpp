#include "engine/ui/slice.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>

#include "arap/volume.hpp"

namespace engine::ui {

namespace {

// Corners of the face opposite corner k, facing out of a positively oriented tet (the order
// arap::boundarySurface uses, so that the cut solid's old faces are the mesh's own).
constexpr int kFaceCorners[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

struct FaceKey {
  std::array<std::uint32_t, 3> sorted;
  std::uint32_t face;  // 4 × tet + opposite corner
  bool operator<(const FaceKey& other) const {
    return sorted != other.sorted ? sorted < other.sorted : face < other.face;
  }
};

}  // namespace

TetFaces buildTetFaces(const arap::Positions& rest, const arap::Tetrahedra& t) {
  const auto count = std::size_t(t.rows());
  TetFaces out;
  out.across.assign(4 * count, TetFaces::kOpen);
  out.reversed.resize(count);
  std::vector<FaceKey> keys;
  keys.reserve(4 * count);
  for (Eigen::Index i = 0; i < t.rows(); ++i) {
    out.reversed[std::size_t(i)] = arap::sixSignedVolume(rest, t, i) < 0;
    for (int k = 0; k < 4; ++k) {
      std::array<std::uint32_t, 3> v = {t(i, kFaceCorners[k][0]), t(i, kFaceCorners[k][1]),
                                        t(i, kFaceCorners[k][2])};
      std::sort(v.begin(), v.end());
      const auto face = std::uint32_t(4 * i + k);
      if (v[0] == v[1] || v[1] == v[2])
        out.across[face] = TetFaces::kDegenerate;
      else
        keys.push_back({v, face});
    }
  }
  std::sort(keys.begin(), keys.end());
  // Runs of equal keys: a pair is an interior face; one alone or more than two stay open.
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i + 1;
    while (j < keys.size() && keys[j].sorted == keys[i].sorted) ++j;
    if (j - i == 2) {
      out.across[keys[i].face] = std::int32_t(keys[i + 1].face / 4);
      out.across[keys[i + 1].face] = std::int32_t(keys[i].face / 4);
    }
    i = j;
  }
  return out;
}

SlicePlane facingPlane(const render::Camera& camera, const render::Bounds& bounds) {
  const glm::dvec3 toEye = camera.eye - camera.target;
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(toEye[a]) > std::abs(toEye[axis])) axis = a;
  SlicePlane plane;
  plane.axis = axis;
  plane.flip = toEye[axis] < 0;
  plane.at = bounds.center()[axis];
  return plane;
}

std::vector<std::uint8_t> tetsBehind(const arap::Positions& p, const arap::Tetrahedra& t,
                                     const SlicePlane& plane) {
  assert(plane.axis >= 0 && plane.axis < 3);
  std::vector<std::uint8_t> kept(std::size_t(t.rows()));
  const int a = plane.axis;
  for (Eigen::Index i = 0; i < t.rows(); ++i) {
    const double c = 0.25 * (p(t(i, 0), a) + p(t(i, 1), a) + p(t(i, 2), a) + p(t(i, 3), a));
    kept[std::size_t(i)] = plane.behind(c);
  }
  return kept;
}

arap::Triangles keptBoundary(const arap::Tetrahedra& t, const TetFaces& faces,
                             std::span<const std::uint8_t> kept, std::size_t* cutFaces) {
  assert(kept.size() == std::size_t(t.rows()) && faces.across.size() == 4 * kept.size());
  // Two passes over the tets, counting then writing, so that the matrix is sized once.
  const auto shown = [&](std::size_t face) {
    const std::int32_t other = faces.across[face];
    return other == TetFaces::kOpen || (other >= 0 && !kept[std::size_t(other)]);
  };
  Eigen::Index rows = 0;
  std::size_t cut = 0;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    if (!kept[i]) continue;
    for (std::size_t k = 0; k < 4; ++k)
      if (shown(4 * i + k)) {
        ++rows;
        cut += faces.across[4 * i + k] >= 0;
      }
  }
  arap::Triangles out(rows, 3);
  Eigen::Index row = 0;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    if (!kept[i]) continue;
    const auto tet = Eigen::Index(i);
    const bool reversed = faces.reversed[i] != 0;
    for (int k = 0; k < 4; ++k) {
      if (!shown(4 * i + std::size_t(k))) continue;
      out(row, 0) = t(tet, kFaceCorners[k][0]);
      out(row, 1) = t(tet, kFaceCorners[k][reversed ? 2 : 1]);
      out(row, 2) = t(tet, kFaceCorners[k][reversed ? 1 : 2]);
      ++row;
    }
  }
  if (cutFaces) *cutFaces = cut;
  return out;
}

void Slice::reset(const arap::Mesh& rest) {
  available_ = rest.tetrahedra.rows() > 0;
  adjacency_ = {};
  on_ = false;
  stale_ = true;
  kept_.clear();
  keptCount_ = cutFaces_ = 0;
  faces_.resize(0, 3);
}

void Slice::setOn(bool on, const SlicePlane& plane) {
  on_ = on && available_;
  if (on_) plane_ = plane;
  stale_ = true;
  if (!on_) {
    kept_.clear();
    keptCount_ = cutFaces_ = 0;
    faces_.resize(0, 3);
  }
}

void Slice::setPlane(const SlicePlane& plane) {
  plane_ = plane;
}

bool Slice::update(const arap::Mesh& rest, const arap::Positions& pose) {
  if (!on_) return false;
  assert(pose.rows() == rest.positions.rows());
  if (adjacency_.reversed.size() != std::size_t(rest.tetrahedra.rows()))
    adjacency_ = buildTetFaces(rest.positions, rest.tetrahedra);
  std::vector<std::uint8_t> kept = tetsBehind(pose, rest.tetrahedra, plane_);
  if (!stale_ && kept == kept_) return false;
  stale_ = false;
  kept_ = std::move(kept);
  keptCount_ = std::size_t(std::count(kept_.begin(), kept_.end(), std::uint8_t(1)));
  faces_ = keptBoundary(rest.tetrahedra, adjacency_, kept_, &cutFaces_);
  return true;
}

}  // namespace engine::ui
