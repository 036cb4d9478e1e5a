#pragma once
// The triangle mesh as plain arrays: the layout every other piece (and the GPU) reads.
#include <cstdint>

#include <Eigen/Core>

namespace arap {

/// #V by 3 vertex positions, row-major so that x, y, z of one vertex are contiguous.
using Positions = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// #F by 3 vertex indices (counter-clockwise seen from outside), row-major.
using Triangles = Eigen::Matrix<std::uint32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

struct Mesh {
  Positions positions;  // #V by 3, in the input file's vertex order
  Triangles triangles;  // #F by 3

  std::size_t vertexCount() const { return static_cast<std::size_t>(positions.rows()); }
  std::size_t faceCount() const { return static_cast<std::size_t>(triangles.rows()); }
};

/// Length of the bounding-box diagonal (0 for an empty mesh).
double boundingBoxDiagonal(const Positions& positions);

}  // namespace arap
