#pragma once
// Tetrahedral meshes: signed volumes and the boundary surface that a volume keeps in
// Mesh::triangles (what is drawn, picked and written to surface formats).
#include <cstddef>

#include <Eigen/Core>

#include "arap/mesh.hpp"

namespace arap {

/// Six times the signed volume of tetrahedron `t`: (p1 − p0) · ((p2 − p0) × (p3 − p0)), positive
/// for a positively oriented tetrahedron.
double sixSignedVolume(const Positions& positions, const Tetrahedra& tetrahedra, Eigen::Index t);

/// Corners of the face opposite corner k of a tetrahedron, in the order that faces out of a
/// positively oriented one (the order boundarySurface lists them in).
inline constexpr int kTetFaceCorners[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

/// The faces used by exactly one tetrahedron, in tetrahedron order and, within one, the faces
/// opposite corners 0, 1, 2, 3: (1,2,3), (0,3,2), (0,1,3), (0,2,1). Those face out of a positively
/// oriented tetrahedron; a negatively oriented one has them reversed, so that each face points
/// away from the tetrahedron it bounds whichever orientation convention the file used. Faces
/// with a repeated vertex are left out. Indices must be in range.
Triangles boundarySurface(const Positions& positions, const Tetrahedra& tetrahedra);

/// How the faces of the tetrahedra are shared (faces with a repeated vertex not counted).
struct TetFaceCounts {
  std::size_t boundary = 0;     // faces of exactly one tetrahedron
  std::size_t interior = 0;     // faces of exactly two
  std::size_t nonManifold = 0;  // faces of more than two
};
TetFaceCounts countTetFaces(const Tetrahedra& tetrahedra);

/// A volume mesh from its positions (#V by 3) and tetrahedra (#T by 4), its triangles the
/// boundary surface.
Mesh makeVolumeMesh(Positions positions, Tetrahedra tetrahedra);

}  // namespace arap
