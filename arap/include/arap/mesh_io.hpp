#pragma once
// Reading and writing meshes. OBJ keeps the order of the `v` lines exactly (scenario vertex
// indices rely on it) and welds nothing; PLY and OFF keep their vertex order too. STL (a triangle
// soup) is welded by exact position, which renumbers its vertices in first-occurrence order.
// Polygons are triangulated as fans. OBJ faces come through tinyobjloader, STL through assimp;
// PLY and OFF have small readers of their own, because assimp holds coordinates in float and
// clamps out-of-range OFF indices. Writing supports OBJ and PLY and is atomic (temporary file +
// rename).
#include <filesystem>
#include <string>
#include <string_view>

#include "arap/file_io.hpp"
#include "arap/mesh.hpp"
#include "arap/result.hpp"

namespace arap {

/// The file's extension in lower case, with its dot (".obj"); empty when it has none.
std::string lowerExtension(const std::filesystem::path& path);

/// Reads OBJ, PLY, OFF or STL by extension. An unusable mesh (unreadable, not a regular file, no
/// faces, an index out of range, a non-finite coordinate, a malformed line) is an Error
/// "FILE:LINE: what is wrong" (the line is left out where the format has none to give).
Result<Mesh> readMesh(const std::filesystem::path& path);

/// Reads a mesh from bytes already in memory; `name` picks the format by its extension and names
/// the mesh in messages. readMesh is this after reading the file (the fuzz targets call it).
Result<Mesh> readMeshFromMemory(const std::string& name, std::string_view bytes);

/// The text writeMesh would write (OBJ or PLY by extension), or why the mesh cannot be written.
Result<std::string> formatMesh(const std::filesystem::path& path, const Mesh& mesh);

/// Writes OBJ or PLY (by extension), atomically, with coordinates in the shortest digits that
/// read back to the same double (std::to_chars), so a write-read round trip is exact.
Result<void> writeMesh(const std::filesystem::path& path, const Mesh& mesh);

}  // namespace arap
