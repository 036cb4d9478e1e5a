// The editor's slice of a volume: the boundary of the tets behind a plane, on generated tet
// bars. The faces must close up (every edge in two of them, turned opposite ways), face out
// (positive enclosed volume), come only from kept tets, and be the faces arap::boundarySurface
// finds for the kept tets taken as a mesh of their own.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>

#include <Eigen/Geometry>

#include "arap/generate.hpp"
#include "arap/volume.hpp"
#include "engine/ui/slice.hpp"

namespace engine::ui {
namespace {

using Face = std::array<std::uint32_t, 3>;

/// A face with its smallest index first, the cyclic order (its orientation) kept.
Face canonical(Face f) {
  std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
  return f;
}

std::multiset<Face> faceSet(const arap::Triangles& t) {
  std::multiset<Face> out;
  for (Eigen::Index f = 0; f < t.rows(); ++f) out.insert(canonical({t(f, 0), t(f, 1), t(f, 2)}));
  return out;
}

/// Every directed edge appears once and its reverse once: closed, two faces an edge, and the
/// faces turned consistently.
bool closedAndConsistent(const arap::Triangles& t) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (Eigen::Index f = 0; f < t.rows(); ++f)
    for (int k = 0; k < 3; ++k) ++directed[{t(f, k), t(f, (k + 1) % 3)}];
  for (const auto& [edge, uses] : directed) {
    const auto back = directed.find({edge.second, edge.first});
    if (uses != 1 || back == directed.end() || back->second != 1) return false;
  }
  return t.rows() > 0;
}

/// Six times the volume the closed surface `t` encloses in `p`.
double enclosedVolume(const arap::Positions& p, const arap::Triangles& t) {
  double v = 0;
  for (Eigen::Index f = 0; f < t.rows(); ++f) {
    const Eigen::Vector3d a = p.row(t(f, 0)), b = p.row(t(f, 1)), c = p.row(t(f, 2));
    v += a.dot(b.cross(c));
  }
  return v;
}

arap::Tetrahedra keptTets(const arap::Tetrahedra& t, const std::vector<std::uint8_t>& kept) {
  arap::Tetrahedra out(Eigen::Index(std::count(kept.begin(), kept.end(), 1)), 4);
  Eigen::Index row = 0;
  for (Eigen::Index i = 0; i < t.rows(); ++i)
    if (kept[std::size_t(i)]) out.row(row++) = t.row(i);
  return out;
}

/// The bar bent in its xz plane about y (a pose the solver could give): x, z on an arc.
arap::Positions bent(const arap::Positions& rest) {
  arap::Positions p = rest;
  for (Eigen::Index v = 0; v < p.rows(); ++v) {
    const double angle = 0.4 * rest(v, 0), r = 2.0 + rest(v, 2);
    p(v, 0) = r * std::sin(angle);
    p(v, 2) = r * std::cos(angle) - 2.0;
  }
  return p;
}

TEST(Slice, BlockCutThroughTheMiddleKeepsTheHalfBehindAsAClosedOutwardSolid) {
  // 2 × 2 × 2 cells of 6 tets; the plane x = 0 runs between cells, so no centroid is on it.
  const arap::Mesh bar = arap::makeTetBar(2, 2, 2);
  ASSERT_EQ(bar.tetrahedra.rows(), 48);
  const TetFaces faces = buildTetFaces(bar.positions, bar.tetrahedra);
  SlicePlane plane;
  plane.axis = 0;
  plane.at = 0.0;
  const auto kept = tetsBehind(bar.positions, bar.tetrahedra, plane);
  for (Eigen::Index i = 0; i < bar.tetrahedra.rows(); ++i) {
    double x = 0;
    for (int k = 0; k < 4; ++k) x += 0.25 * bar.positions(bar.tetrahedra(i, k), 0);
    EXPECT_EQ(kept[std::size_t(i)] != 0, x < 0) << "tet " << i;
  }
  ASSERT_EQ(std::count(kept.begin(), kept.end(), 1), 24);

  std::size_t cut = 0;
  const arap::Triangles t = keptBoundary(bar.tetrahedra, faces, kept, &cut);
  // The half is 1 × 2 × 2 cells: two x sides of 2·2 cells, four others of 1·2, two triangles a
  // cell side: 2·(4 + 2 + 2)·2 = 32, of which the cut side x = 0 has 2·2·2 = 8.
  EXPECT_EQ(t.rows(), 32);
  EXPECT_EQ(cut, 8u);
  EXPECT_TRUE(closedAndConsistent(t));
  // Outward: the enclosed volume is the half box's, [−1, 0] × [−0.125, 0.125]², six times over.
  EXPECT_NEAR(enclosedVolume(bar.positions, t), 6 * 1.0 * 0.25 * 0.25, 1e-12);
  // Only kept tets' vertices, and every one with x ≤ 0.
  for (Eigen::Index f = 0; f < t.rows(); ++f)
    for (int k = 0; k < 3; ++k) EXPECT_LE(bar.positions(t(f, k), 0), 1e-12);
  EXPECT_EQ(faceSet(t),
            faceSet(arap::boundarySurface(bar.positions, keptTets(bar.tetrahedra, kept))));
}

TEST(Slice, AllKeptIsTheMeshsOwnBoundaryAndNoneKeptIsEmpty) {
  const arap::Mesh bar = arap::makeTetBar(4, 2, 3);
  const TetFaces faces = buildTetFaces(bar.positions, bar.tetrahedra);
  const std::vector<std::uint8_t> all(std::size_t(bar.tetrahedra.rows()), 1);
  std::size_t cut = 99;
  EXPECT_EQ(faceSet(keptBoundary(bar.tetrahedra, faces, all, &cut)), faceSet(bar.triangles));
  EXPECT_EQ(cut, 0u);
  const std::vector<std::uint8_t> none(all.size(), 0);
  EXPECT_EQ(keptBoundary(bar.tetrahedra, faces, none).rows(), 0);
}

TEST(Slice, ACutThroughCellsOfABentPoseClosesUpAndFacesOut) {
  // A plane across z (normal −z: the lower part goes) through the middle of cells, so the cut
  // is a staircase of tet faces; kept tets are judged in the bent pose, oriented by the rest's.
  const arap::Mesh bar = arap::makeTetBar(16, 3, 5);
  const arap::Positions pose = bent(bar.positions);
  SlicePlane plane;
  plane.axis = 2;
  plane.flip = true;
  plane.at = -0.2;
  const auto kept = tetsBehind(pose, bar.tetrahedra, plane);
  const auto count = std::count(kept.begin(), kept.end(), 1);
  ASSERT_GT(count, 0);
  ASSERT_LT(count, bar.tetrahedra.rows());
  for (Eigen::Index i = 0; i < bar.tetrahedra.rows(); ++i) {
    double z = 0;
    for (int k = 0; k < 4; ++k) z += 0.25 * pose(bar.tetrahedra(i, k), 2);
    EXPECT_EQ(kept[std::size_t(i)] != 0, z > plane.at) << "tet " << i;
  }
  const TetFaces faces = buildTetFaces(bar.positions, bar.tetrahedra);
  std::size_t cut = 0;
  const arap::Triangles t = keptBoundary(bar.tetrahedra, faces, kept, &cut);
  EXPECT_GT(cut, 0u);
  EXPECT_TRUE(closedAndConsistent(t));
  // Outward in the pose: the surface encloses the kept tets' volume, positive.
  double keptVolume = 0;
  for (Eigen::Index i = 0; i < bar.tetrahedra.rows(); ++i)
    if (kept[std::size_t(i)]) keptVolume += arap::sixSignedVolume(pose, bar.tetrahedra, i);
  EXPECT_GT(keptVolume, 0);
  EXPECT_NEAR(enclosedVolume(pose, t), keptVolume, 1e-9 * keptVolume);
  EXPECT_EQ(faceSet(t),
            faceSet(arap::boundarySurface(bar.positions, keptTets(bar.tetrahedra, kept))));
}

TEST(Slice, NegativelyOrientedTetsStillFaceOut) {
  arap::Mesh bar = arap::makeTetBar(3, 2, 2);
  for (Eigen::Index i = 0; i < bar.tetrahedra.rows(); i += 2)
    std::swap(bar.tetrahedra(i, 0), bar.tetrahedra(i, 1));  // every other tet turned inside out
  const TetFaces faces = buildTetFaces(bar.positions, bar.tetrahedra);
  SlicePlane plane;
  plane.axis = 0;
  plane.at = 0.1;
  const auto kept = tetsBehind(bar.positions, bar.tetrahedra, plane);
  const arap::Triangles t = keptBoundary(bar.tetrahedra, faces, kept);
  EXPECT_TRUE(closedAndConsistent(t));
  EXPECT_GT(enclosedVolume(bar.positions, t), 0);
}

TEST(Slice, FacesAreMadeAgainOnlyWhenTheKeptSetChanges) {
  const arap::Mesh bar = arap::makeTetBar(8, 2, 2);
  Slice slice;
  slice.reset(bar);
  ASSERT_TRUE(slice.available());
  EXPECT_FALSE(slice.update(bar, bar.positions)) << "off: nothing to do";
  SlicePlane plane;
  plane.axis = 0;
  plane.at = 0.05;  // inside the cells of x ∈ [0, 0.25]
  slice.setOn(true, plane);
  ASSERT_TRUE(slice.update(bar, bar.positions));
  const arap::Triangles first = slice.faces();
  EXPECT_GT(first.rows(), 0);
  // A pose moved by less than any centroid's distance to the plane keeps the set.
  arap::Positions moved = bar.positions;
  moved.col(1).array() += 0.3;
  moved.col(0).array() += 0.01;
  EXPECT_FALSE(slice.update(bar, moved));
  EXPECT_EQ(slice.faces(), first);
  // Moved past some centroids (those of a cell's tets lie 1/16 to 3/16 of its 0.25 width from
  // its low side): fewer tets behind x = 0.05.
  moved.col(0).array() += 0.2;
  EXPECT_TRUE(slice.update(bar, moved));
  EXPECT_LT(slice.keptCount(), std::size_t(bar.tetrahedra.rows()) / 2);
  EXPECT_GT(slice.keptCount(), 0u);
  EXPECT_TRUE(closedAndConsistent(slice.faces()));
  slice.setOn(false);
  EXPECT_EQ(slice.faces().rows(), 0);

  // A surface cannot be sliced.
  arap::Mesh surface = arap::makeTube(8, 6);
  slice.reset(surface);
  EXPECT_FALSE(slice.available());
  slice.setOn(true, plane);
  EXPECT_FALSE(slice.on());
}

TEST(Slice, TheFacingPlaneCutsTheNearHalfAcrossTheViewAxis) {
  const arap::Mesh bar = arap::makeTetBar(4, 2, 2);
  const render::Bounds bounds = render::boundsOf(bar.positions);
  render::Camera camera = render::homeView(bounds, 640, 400);  // looks down −z
  SlicePlane plane = facingPlane(camera, bounds);
  EXPECT_EQ(plane.axis, 2);
  EXPECT_FALSE(plane.flip);
  EXPECT_NEAR(plane.at, bounds.center().z, 1e-12);
  EXPECT_TRUE(plane.behind(bounds.min.z));  // the far side stays
  camera.eye = camera.target + glm::dvec3(-3.0, 0.5, 1.0);
  plane = facingPlane(camera, bounds);
  EXPECT_EQ(plane.axis, 0);
  EXPECT_TRUE(plane.flip);
  EXPECT_TRUE(plane.behind(bounds.max.x));
  EXPECT_FALSE(plane.behind(bounds.min.x));
}

}  // namespace
}  // namespace engine::ui
