#pragma once
// The format readers behind readMesh, and the few helpers they share. Every reader returns the
// mesh in the file's vertex order, or an Error "FILE:LINE: what is wrong" (no LINE where the
// format has no lines to point at). `file` is the name used in messages.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "arap/mesh.hpp"
#include "arap/result.hpp"
#include "arap/volume.hpp"

namespace arap::detail {

Result<Mesh> readObj(const std::string& file, std::string_view text);
Result<Mesh> readPly(const std::string& file, std::string_view bytes);
Result<Mesh> readOff(const std::string& file, std::string_view text);
/// STL through assimp, welded by exact position (first occurrence keeps its place).
Result<Mesh> readStl(const std::string& file, std::string_view bytes);

/// Medit ASCII .mesh: Vertices, Triangles, Tetrahedra (other sections skipped).
Result<Mesh> readMedit(const std::string& file, std::string_view text);
/// TetGen: the .node file's points and the .ele file's tetrahedra, numbered from the .node's
/// first point number (0 or 1).
Result<Mesh> readTetGen(const std::string& nodeFile, std::string_view node,
                        const std::string& eleFile, std::string_view ele);
/// Gmsh ASCII .msh, format 2.2 or 4.1: nodes, and tetrahedra (or, without any, triangles).
Result<Mesh> readGmsh(const std::string& file, std::string_view text);

/// Appends the fan triangulation (p0, pk, pk+1) of a polygon with `count` >= 3 corners.
inline void appendFan(std::vector<std::uint32_t>& triangles, const std::uint32_t* polygon,
                      std::size_t count) {
  for (std::size_t k = 1; k + 1 < count; ++k) {
    triangles.push_back(polygon[0]);
    triangles.push_back(polygon[k]);
    triangles.push_back(polygon[k + 1]);
  }
}

/// `xyz` holds 3 doubles per vertex, `triangles` 3 indices per face.
inline Mesh makeMesh(const std::vector<double>& xyz, const std::vector<std::uint32_t>& triangles) {
  Mesh mesh;
  mesh.positions =
      Eigen::Map<const Positions>(xyz.data(), static_cast<Eigen::Index>(xyz.size() / 3), 3);
  mesh.triangles = Eigen::Map<const Triangles>(triangles.data(),
                                               static_cast<Eigen::Index>(triangles.size() / 3), 3);
  return mesh;
}

/// A volume mesh (triangles: its boundary surface) when there are tetrahedra, else the surface
/// of `triangles`. `tets` holds 4 indices per tetrahedron.
inline Mesh makeMesh(const std::vector<double>& xyz, const std::vector<std::uint32_t>& triangles,
                     const std::vector<std::uint32_t>& tets) {
  if (tets.empty()) return makeMesh(xyz, triangles);
  return makeVolumeMesh(
      Eigen::Map<const Positions>(xyz.data(), static_cast<Eigen::Index>(xyz.size() / 3), 3),
      Eigen::Map<const Tetrahedra>(tets.data(), static_cast<Eigen::Index>(tets.size() / 4), 4));
}

}  // namespace arap::detail
