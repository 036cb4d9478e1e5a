#include "engine/ui/slice.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>

#include "arap/volume.hpp"

namespace engine::ui {

namespace {

// A face by its two larger vertices (the smallest is the bucket it sits in), then its id.
struct FaceEntry {
  std::uint64_t rest;  // middle << 32 | largest
  std::uint32_t face;  // 4 × tet + opposite corner
  bool operator<(const FaceEntry& other) const {
    return rest != other.rest ? rest < other.rest : face < other.face;
  }
};

}  // namespace

TetFaces buildTetFaces(const arap::Positions& rest, const arap::Tetrahedra& t) {
  const auto count = std::size_t(t.rows());
  TetFaces out;
  out.across.assign(4 * count, TetFaces::kOpen);
  out.reversed.resize(count);
  // Faces bucketed by their smallest vertex (a counting sort), then matched within each bucket,
  // which holds a few dozen faces: linear but for those small sorts (100k tets: 18 ms).
  std::vector<std::array<std::uint32_t, 3>> sorted(4 * count);
  std::uint32_t vertices = 0;
  for (Eigen::Index i = 0; i < t.rows(); ++i) {
    out.reversed[std::size_t(i)] = arap::sixSignedVolume(rest, t, i) < 0;
    for (int k = 0; k < 4; ++k) {
      auto& v = sorted[std::size_t(4 * i + k)];
      v = {t(i, arap::kTetFaceCorners[k][0]), t(i, arap::kTetFaceCorners[k][1]),
           t(i, arap::kTetFaceCorners[k][2])};
      std::sort(v.begin(), v.end());
      vertices = std::max(vertices, v[2] + 1);
    }
  }
  std::vector<std::uint32_t> offsets(std::size_t(vertices) + 1, 0);
  for (std::size_t f = 0; f < sorted.size(); ++f) {
    const auto& v = sorted[f];
    if (v[0] == v[1] || v[1] == v[2])
      out.across[f] = TetFaces::kDegenerate;
    else
      ++offsets[v[0] + 1];
  }
  for (std::size_t v = 0; v < vertices; ++v) offsets[v + 1] += offsets[v];
  std::vector<FaceEntry> entries(offsets.back());
  std::vector<std::uint32_t> next(offsets.begin(), offsets.end() - 1);
  for (std::size_t f = 0; f < sorted.size(); ++f) {
    if (out.across[f] == TetFaces::kDegenerate) continue;
    const auto& v = sorted[f];
    entries[next[v[0]]++] = {std::uint64_t(v[1]) << 32 | v[2], std::uint32_t(f)};
  }
  // Runs of equal faces in a bucket: a pair is an interior face; one alone or more than two stay
  // open.
  for (std::size_t v = 0; v < vertices; ++v) {
    const auto begin = entries.begin() + offsets[v], end = entries.begin() + offsets[v + 1];
    std::sort(begin, end);
    for (auto i = begin; i != end;) {
      auto j = i + 1;
      while (j != end && j->rest == i->rest) ++j;
      if (j - i == 2) {
        out.across[i->face] = std::int32_t((i + 1)->face / 4);
        out.across[(i + 1)->face] = std::int32_t(i->face / 4);
      }
      i = j;
    }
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
      out(row, 0) = t(tet, arap::kTetFaceCorners[k][0]);
      out(row, 1) = t(tet, arap::kTetFaceCorners[k][reversed ? 2 : 1]);
      out(row, 2) = t(tet, arap::kTetFaceCorners[k][reversed ? 1 : 2]);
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
