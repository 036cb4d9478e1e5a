#pragma once
// The volume format writers behind formatMeshFiles (OBJ and PLY are in mesh_io.cpp). Each takes
// a mesh already checked as writable and returns the file's text.
#include <string>

#include "arap/mesh.hpp"

namespace arap::detail {

/// Medit ASCII .mesh: vertices, the triangles, and the tetrahedra of a volume.
std::string formatMedit(const Mesh& mesh);

struct TetGenText {
  std::string node, ele;
};
/// TetGen .node and .ele, numbered from 0 (the mesh must be a volume).
TetGenText formatTetGen(const Mesh& mesh);

/// Gmsh .msh 4.1 ASCII: the tetrahedra of a volume, or the triangles of a surface.
std::string formatGmsh(const Mesh& mesh);

}  // namespace arap::detail
