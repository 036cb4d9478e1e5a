// Boundary faces by sorting: every tetrahedron face keyed by its sorted corners, so faces shared
// by two tetrahedra sit next to each other and one pass keeps the faces that appear once.
#include "arap/volume.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

namespace arap {
namespace {

struct FaceKey {
  std::array<std::uint32_t, 3> sorted;
  std::uint32_t face;  // 4 × tetrahedron + opposite corner
  bool operator<(const FaceKey& other) const {
    return sorted != other.sorted ? sorted < other.sorted : face < other.face;
  }
};

// Every face of every tetrahedron with three distinct corners, sorted so that the copies of one
// face are adjacent; `visit(begin, end)` sees each run.
template <class Visit>
void forEachFace(const Tetrahedra& t, Visit visit) {
  std::vector<FaceKey> keys;
  keys.reserve(4 * static_cast<std::size_t>(t.rows()));
  for (Eigen::Index i = 0; i < t.rows(); ++i) {
    for (int k = 0; k < 4; ++k) {
      std::array<std::uint32_t, 3> v = {t(i, kTetFaceCorners[k][0]), t(i, kTetFaceCorners[k][1]),
                                        t(i, kTetFaceCorners[k][2])};
      if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) continue;
      std::sort(v.begin(), v.end());
      keys.push_back({v, static_cast<std::uint32_t>(4 * i + k)});
    }
  }
  std::sort(keys.begin(), keys.end());
  for (std::size_t begin = 0; begin < keys.size();) {
    std::size_t end = begin + 1;
    while (end < keys.size() && keys[end].sorted == keys[begin].sorted) ++end;
    visit(keys.data() + begin, keys.data() + end);
    begin = end;
  }
}

}  // namespace

double sixSignedVolume(const Positions& p, const Tetrahedra& t, Eigen::Index i) {
  const Eigen::Vector3d p0 = p.row(t(i, 0)).transpose();
  const Eigen::Vector3d a = p.row(t(i, 1)).transpose() - p0;
  const Eigen::Vector3d b = p.row(t(i, 2)).transpose() - p0;
  const Eigen::Vector3d c = p.row(t(i, 3)).transpose() - p0;
  return a.dot(b.cross(c));
}

Triangles boundarySurface(const Positions& p, const Tetrahedra& t) {
  assert(t.size() == 0 || t.maxCoeff() < static_cast<std::uint32_t>(p.rows()));
  std::vector<std::uint32_t> single;
  forEachFace(t, [&](const FaceKey* begin, const FaceKey* end) {
    if (end - begin == 1) single.push_back(begin->face);
  });
  std::sort(single.begin(), single.end());

  Triangles out(static_cast<Eigen::Index>(single.size()), 3);
  for (std::size_t f = 0; f < single.size(); ++f) {
    const Eigen::Index tet = single[f] / 4;
    const int k = static_cast<int>(single[f] % 4);
    const bool reversed = sixSignedVolume(p, t, tet) < 0;
    const auto row = static_cast<Eigen::Index>(f);
    out(row, 0) = t(tet, kTetFaceCorners[k][0]);
    out(row, 1) = t(tet, kTetFaceCorners[k][reversed ? 2 : 1]);
    out(row, 2) = t(tet, kTetFaceCorners[k][reversed ? 1 : 2]);
  }
  return out;
}

TetFaceCounts countTetFaces(const Tetrahedra& t) {
  TetFaceCounts counts;
  forEachFace(t, [&](const FaceKey* begin, const FaceKey* end) {
    const auto uses = end - begin;
    ++(uses == 1 ? counts.boundary : uses == 2 ? counts.interior : counts.nonManifold);
  });
  return counts;
}

Mesh makeVolumeMesh(Positions positions, Tetrahedra tetrahedra) {
  Mesh mesh;
  mesh.triangles = boundarySurface(positions, tetrahedra);
  mesh.positions = std::move(positions);
  mesh.tetrahedra = std::move(tetrahedra);
  return mesh;
}

}  // namespace arap
