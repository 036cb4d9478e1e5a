// Scenario and mesh generators: the bend rule of the shared scenarios, and the default mesh.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "arap/generate.hpp"
#include "arap/volume.hpp"

namespace arap {

Scenario makeBendScenario(const Mesh& mesh, double fraction, double degrees) {
  const Positions& p = mesh.positions;
  const Eigen::RowVector3d lo = p.colwise().minCoeff(), hi = p.colwise().maxCoeff();
  const Eigen::RowVector3d extent = hi - lo;
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int x, int y) { return extent[x] > extent[y]; });
  const int a = order[0], b = order[1];

  Scenario s;
  s.name = "bend";
  HandleGroup handle;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (Eigen::Index v = 0; v < p.rows(); ++v) {
    if (p(v, a) <= lo[a] + fraction * extent[a])
      s.constraints.fixed.push_back(static_cast<std::uint32_t>(v));
    else if (p(v, a) >= hi[a] - fraction * extent[a]) {
      handle.vertices.push_back(static_cast<std::uint32_t>(v));
      centroid += p.row(v).transpose();
    }
  }
  if (!handle.vertices.empty()) centroid /= static_cast<double>(handle.vertices.size());
  const Eigen::Vector3d ea = Eigen::Vector3d::Unit(a), eb = Eigen::Vector3d::Unit(b);
  handle.transform.translate = 0.25 * extent[a] * eb;
  handle.transform.axis = ea.cross(eb);
  handle.transform.degrees = degrees;
  handle.transform.pivot = centroid;
  s.constraints.handles.push_back(std::move(handle));
  s.iterations = 100;
  return s;
}

Mesh makeTube(int segments, int sides) {
  const double length = 2.0, radius = 0.25;
  Mesh m;
  const int ringCount = segments + 1;
  m.positions.resize(ringCount * sides + 2, 3);
  for (int r = 0; r < ringCount; ++r) {
    const double x = -0.5 * length + length * r / segments;
    for (int s = 0; s < sides; ++s) {
      const double phi = 2.0 * std::numbers::pi * s / sides;
      m.positions.row(r * sides + s) << x, radius * std::cos(phi), radius * std::sin(phi);
    }
  }
  const int left = ringCount * sides, right = left + 1;
  m.positions.row(left) << -0.5 * length, 0, 0;
  m.positions.row(right) << 0.5 * length, 0, 0;

  m.triangles.resize(2 * segments * sides + 2 * sides, 3);
  Eigen::Index f = 0;
  auto id = [&](int r, int s) { return static_cast<std::uint32_t>(r * sides + (s % sides)); };
  for (int r = 0; r < segments; ++r)
    for (int s = 0; s < sides; ++s) {
      // Outward-facing: the ring's angle increases counter-clockwise seen from +x.
      m.triangles.row(f++) << id(r, s), id(r, s + 1), id(r + 1, s + 1);
      m.triangles.row(f++) << id(r, s), id(r + 1, s + 1), id(r + 1, s);
    }
  for (int s = 0; s < sides; ++s) {
    m.triangles.row(f++) << static_cast<std::uint32_t>(left), id(0, s + 1), id(0, s);
    m.triangles.row(f++) << static_cast<std::uint32_t>(right), id(segments, s), id(segments, s + 1);
  }
  return m;
}

Mesh makeTetBar(int nx, int ny, int nz) {
  const Eigen::Vector3d lo(-1.0, -0.125, -0.125), size(2.0, 0.25, 0.25);
  const int cells[3] = {nx, ny, nz};
  Positions p((nx + 1) * (ny + 1) * (nz + 1), 3);
  auto id = [&](int i, int j, int k) {
    return static_cast<std::uint32_t>(i + (nx + 1) * (j + (ny + 1) * k));
  };
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        const int at[3] = {i, j, k};
        for (int axis = 0; axis < 3; ++axis)
          p(id(i, j, k), axis) = lo[axis] + size[axis] * at[axis] / cells[axis];
      }

  // The 6 tetrahedra of a cell are the monotone paths from corner 000 to 111, one per order of
  // the three axes (Kuhn's split); half of them come out negatively oriented and get two
  // corners swapped.
  constexpr int kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  Tetrahedra t(6 * nx * ny * nz, 4);
  Eigen::Index row = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (const auto& order : kOrders) {
          int corner[3] = {i, j, k};
          t(row, 0) = id(corner[0], corner[1], corner[2]);
          for (int step = 0; step < 3; ++step) {
            ++corner[order[step]];
            t(row, step + 1) = id(corner[0], corner[1], corner[2]);
          }
          if (sixSignedVolume(p, t, row) < 0) std::swap(t(row, 2), t(row, 3));
          ++row;
        }
  return makeVolumeMesh(std::move(p), std::move(t));
}

Mesh makePlanarL(int cells) {
  const double h = 2.0 / cells;
  const int width = cells / 4;  // the arm's and the leg's width, in cells
  // A grid point (i, j) is in the L when one of its cells is.
  auto inside = [&](int i, int j) { return j <= width || i <= width; };
  std::vector<std::int64_t> id((cells + 1) * (cells + 1), -1);
  std::vector<double> xyz;
  for (int j = 0; j <= cells; ++j)
    for (int i = 0; i <= cells; ++i)
      if (inside(i, j)) {
        id[j * (cells + 1) + i] = static_cast<std::int64_t>(xyz.size() / 3);
        xyz.insert(xyz.end(), {i * h, j * h, 0.0});
      }
  std::vector<std::uint32_t> tri;
  auto at = [&](int i, int j) { return static_cast<std::uint32_t>(id[j * (cells + 1) + i]); };
  for (int j = 0; j < cells; ++j)
    for (int i = 0; i < cells; ++i) {
      if (j >= width && i >= width) continue;  // the cell is outside the L
      tri.insert(tri.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      tri.insert(tri.end(), {at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  Mesh m;
  m.positions =
      Eigen::Map<const Positions>(xyz.data(), static_cast<Eigen::Index>(xyz.size() / 3), 3);
  m.triangles =
      Eigen::Map<const Triangles>(tri.data(), static_cast<Eigen::Index>(tri.size() / 3), 3);
  return m;
}

}  // namespace arap
