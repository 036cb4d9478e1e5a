#pragma once
// The mesh as plain arrays: the layout every other piece (and the GPU) reads. A surface is
// triangles only; a volume (tetrahedral) mesh also has tetrahedra, and its triangles are then its
// boundary surface (outward), which is what is drawn, picked and lassoed.
#include <cstdint>

#include <Eigen/Core>

namespace arap {

/// #V by 3 vertex positions, row-major so that x, y, z of one vertex are contiguous.
using Positions = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// #F by 3 vertex indices (counter-clockwise seen from outside), row-major.
using Triangles = Eigen::Matrix<std::uint32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// #T by 4 vertex indices, in the file's order. Positively oriented means
/// (p1 − p0) · ((p2 − p0) × (p3 − p0)) > 0; `arap check` counts the others as inverted.
using Tetrahedra = Eigen::Matrix<std::uint32_t, Eigen::Dynamic, 4, Eigen::RowMajor>;

struct Mesh {
  Positions positions;    // #V by 3, in the input file's vertex order
  Triangles triangles;    // #F by 3 (a volume's boundary surface)
  Tetrahedra tetrahedra;  // #T by 4; empty for a surface

  std::size_t vertexCount() const { return static_cast<std::size_t>(positions.rows()); }
  std::size_t faceCount() const { return static_cast<std::size_t>(triangles.rows()); }
  std::size_t tetCount() const { return static_cast<std::size_t>(tetrahedra.rows()); }
  bool isVolume() const { return tetrahedra.rows() > 0; }
};

/// Length of the bounding-box diagonal (0 for an empty mesh).
double boundingBoxDiagonal(const Positions& positions);

}  // namespace arap
