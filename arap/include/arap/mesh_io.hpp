#pragma once
// Reading and writing meshes. OBJ keeps the order of the `v` lines exactly (scenario vertex
// indices rely on it) and welds nothing; PLY and OFF keep their vertex order too. STL (a triangle
// soup) is welded by exact position, which renumbers its vertices in first-occurrence order.
// Polygons are triangulated as fans. OBJ faces come through tinyobjloader, STL through assimp;
// PLY and OFF have small readers of their own, because assimp holds coordinates in float and
// clamps out-of-range OFF indices. Volume (tetrahedral) meshes: Medit .mesh, TetGen .node + .ele
// and Gmsh .msh (2.2 and 4.1), all ASCII and read here; vertex order is the file's (Gmsh's node
// tags are numbered in order of appearance), and the boundary surface is computed from the
// tetrahedra (boundarySurface). Writing supports OBJ, PLY, .mesh, .node + .ele and .msh (4.1)
// and is atomic (temporary files + rename); a volume written to OBJ or PLY is its boundary
// surface with all its vertices.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "arap/file_io.hpp"
#include "arap/mesh.hpp"
#include "arap/result.hpp"

namespace arap {

/// The file's extension in lower case, with its dot (".obj"); empty when it has none.
std::string lowerExtension(const std::filesystem::path& path);

/// Reads OBJ, PLY, OFF, STL, .mesh, .msh or TetGen by extension; X.node and X.ele both read the
/// pair X.node + X.ele. An unusable mesh (unreadable, not a regular file, no
/// faces, an index out of range, a non-finite coordinate, a malformed line) is an Error
/// "FILE:LINE: what is wrong" (the line is left out where the format has none to give).
Result<Mesh> readMesh(const std::filesystem::path& path);

/// Reads a mesh from bytes already in memory; `name` picks the format by its extension and names
/// the mesh in messages. readMesh is this after reading the file (the fuzz targets call it).
/// TetGen, two files, goes through readTetGenFromMemory instead.
Result<Mesh> readMeshFromMemory(const std::string& name, std::string_view bytes);

/// A TetGen mesh from the texts of its .node and .ele files (names for messages).
Result<Mesh> readTetGenFromMemory(const std::string& nodeName, std::string_view node,
                                  const std::string& eleName, std::string_view ele);

/// The text writeMesh would write (OBJ, PLY, .mesh or .msh by extension), or why the mesh
/// cannot be written. TetGen writes two files: see formatMeshFiles.
Result<std::string> formatMesh(const std::filesystem::path& path, const Mesh& mesh);

/// The files writeMesh would write: one, or X.node and X.ele for a path ending in either (a
/// TetGen file needs a volume), for writeFilesAtomically together with other outputs.
Result<std::vector<OutputFile>> formatMeshFiles(const std::filesystem::path& path,
                                                const Mesh& mesh);

/// Writes any format formatMeshFiles does, atomically (both TetGen files or neither), with
/// coordinates in the shortest digits that read back to the same double (std::to_chars), so a
/// write-read round trip is exact.
Result<void> writeMesh(const std::filesystem::path& path, const Mesh& mesh);

}  // namespace arap
