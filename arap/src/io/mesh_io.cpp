// Choosing a reader or writer by extension, STL through assimp, and writing OBJ / PLY here; the
// volume formats have files of their own.
#include "arap/mesh_io.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "mesh_readers.hpp"
#include "mesh_writers.hpp"
#include "number_text.hpp"

namespace arap {

std::string lowerExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

namespace {

using detail::appendNumber;

constexpr const char* kReadable = "(expected .obj, .ply, .off, .stl, .mesh, .node, .ele or .msh)";
constexpr const char* kWritable = "(expected .obj, .ply, .mesh, .node, .ele or .msh)";

bool isReadable(const std::string& ext) {
  for (const char* known : {".obj", ".ply", ".off", ".stl", ".mesh", ".node", ".ele", ".msh"})
    if (ext == known) return true;
  return false;
}

bool isTetGen(const std::string& ext) {
  return ext == ".node" || ext == ".ele";
}

// The TetGen pair a path names: X.node and X.ele beside it, whichever of the two it is.
std::pair<std::filesystem::path, std::filesystem::path> tetGenPair(std::filesystem::path path) {
  std::filesystem::path ele = path;
  const bool upper = path.extension().string() != lowerExtension(path);
  path.replace_extension(upper ? ".NODE" : ".node");
  ele.replace_extension(upper ? ".ELE" : ".ele");
  return {path, ele};
}

std::string formatObj(const Mesh& mesh) {
  std::string out;
  out.reserve(mesh.vertexCount() * 64 + mesh.faceCount() * 24 + 64);
  for (Eigen::Index v = 0; v < mesh.positions.rows(); ++v) {
    out += 'v';
    for (int axis = 0; axis < 3; ++axis) {
      out += ' ';
      appendNumber(out, mesh.positions(v, axis));
    }
    out += '\n';
  }
  for (Eigen::Index f = 0; f < mesh.triangles.rows(); ++f) {
    out += 'f';
    for (int corner = 0; corner < 3; ++corner) {
      out += ' ';
      appendNumber(out, std::uint64_t{mesh.triangles(f, corner)} + 1);  // OBJ counts from 1
    }
    out += '\n';
  }
  return out;
}

std::string formatPly(const Mesh& mesh) {
  std::string out;
  out.reserve(mesh.vertexCount() * 64 + mesh.faceCount() * 24 + 256);
  out += "ply\nformat ascii 1.0\nelement vertex ";
  appendNumber(out, std::uint64_t{mesh.vertexCount()});
  out += "\nproperty double x\nproperty double y\nproperty double z\nelement face ";
  appendNumber(out, std::uint64_t{mesh.faceCount()});
  out += "\nproperty list uchar uint vertex_indices\nend_header\n";
  for (Eigen::Index v = 0; v < mesh.positions.rows(); ++v) {
    for (int axis = 0; axis < 3; ++axis) {
      if (axis > 0) out += ' ';
      appendNumber(out, mesh.positions(v, axis));
    }
    out += '\n';
  }
  for (Eigen::Index f = 0; f < mesh.triangles.rows(); ++f) {
    out += '3';
    for (int corner = 0; corner < 3; ++corner) {
      out += ' ';
      appendNumber(out, std::uint64_t{mesh.triangles(f, corner)});
    }
    out += '\n';
  }
  return out;
}

// A written mesh must be one we can read again.
Result<void> checkWritable(const std::string& file, const Mesh& mesh) {
  if (!mesh.positions.allFinite())
    return makeError(file + ": cannot write a mesh with non-finite coordinates");
  if (mesh.triangles.size() > 0 && mesh.triangles.maxCoeff() >= mesh.vertexCount())
    return makeError(file + ": cannot write a mesh with a face index out of range");
  if (mesh.tetrahedra.size() > 0 && mesh.tetrahedra.maxCoeff() >= mesh.vertexCount())
    return makeError(file + ": cannot write a mesh with a tetrahedron index out of range");
  return {};
}

// assimp's reason without what only makes sense inside assimp: reading from memory, it names
// the data after a placeholder file ("$$$___magic___$$$.stl").
std::string assimpReason(std::string reason) {
  reason = reason.substr(0, reason.find('\n'));
  for (std::string_view noise :
       {" for $$$___magic___$$$.stl", "$$$___magic___$$$.stl", "STL: ", "STL:"}) {
    for (auto pos = reason.find(noise); pos != std::string::npos; pos = reason.find(noise))
      reason.erase(pos, noise.size());
  }
  while (!reason.empty() && (reason.back() == '.' || reason.back() == ' ')) reason.pop_back();
  constexpr std::size_t kMaxShown = 120;
  if (reason.size() > kMaxShown) reason = reason.substr(0, kMaxShown) + "...";
  return reason.empty() ? "unknown reason" : reason;
}

}  // namespace

namespace detail {

Result<Mesh> readStl(const std::string& file, std::string_view bytes) {
  if (bytes.empty()) return makeError(file + ": empty file");
  Assimp::Importer importer;
  // No post-processing: JoinIdenticalVertices also compares the per-facet normals (so it would
  // not weld a smooth surface) and uses a tolerance; the weld below is by exact position.
  const aiScene* scene = importer.ReadFileFromMemory(bytes.data(), bytes.size(), 0, "stl");
  if (!scene)
    return makeError(file + ": not a readable STL file (" +
                     assimpReason(importer.GetErrorString()) + ")");

  struct KeyHash {
    std::size_t operator()(const std::array<std::uint32_t, 3>& key) const {
      std::uint64_t h = key[0];
      h = h * 0x9E3779B97F4A7C15ull ^ key[1];
      h = h * 0x9E3779B97F4A7C15ull ^ key[2];
      return static_cast<std::size_t>(h ^ (h >> 29));
    }
  };
  std::unordered_map<std::array<std::uint32_t, 3>, std::uint32_t, KeyHash> indexOf;
  std::vector<double> xyz;
  std::vector<std::uint32_t> triangles;
  std::vector<std::uint32_t> polygon;
  std::size_t facet = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* part = scene->mMeshes[m];
    for (unsigned f = 0; f < part->mNumFaces; ++f, ++facet) {
      const aiFace& face = part->mFaces[f];
      if (face.mNumIndices < 3)
        return makeError(file + ": facet " + std::to_string(facet) + " has fewer than 3 vertices");
      polygon.clear();
      for (unsigned k = 0; k < face.mNumIndices; ++k) {
        const aiVector3D& p = part->mVertices[face.mIndices[k]];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
          return makeError(file + ": facet " + std::to_string(facet) + " has a non-finite vertex");
        // +0.0f stops -0 and +0, the same position, from keeping two vertices.
        const std::array<std::uint32_t, 3> key = {std::bit_cast<std::uint32_t>(p.x + 0.0f),
                                                  std::bit_cast<std::uint32_t>(p.y + 0.0f),
                                                  std::bit_cast<std::uint32_t>(p.z + 0.0f)};
        auto [it, inserted] = indexOf.try_emplace(key, static_cast<std::uint32_t>(xyz.size() / 3));
        if (inserted) xyz.insert(xyz.end(), {double{p.x}, double{p.y}, double{p.z}});
        polygon.push_back(it->second);
      }
      appendFan(triangles, polygon.data(), polygon.size());
    }
  }
  return makeMesh(xyz, triangles);
}

}  // namespace detail

Result<Mesh> readMeshFromMemory(const std::string& name, std::string_view bytes) {
  const std::string ext = lowerExtension(name);
  if (!isReadable(ext)) return makeError(name + ": unknown mesh format " + kReadable);
  if (isTetGen(ext))
    return makeError(name +
                     ": a TetGen mesh is two files (.node and .ele): read it from its files");
  // A UTF-8 byte-order mark would otherwise glue itself to the first keyword, and the first
  // `v` line of an OBJ would be skipped as an unknown one. (Binary STL has no text to mark.)
  constexpr std::string_view kByteOrderMark = "\xEF\xBB\xBF";
  if (ext != ".stl" && bytes.starts_with(kByteOrderMark)) bytes.remove_prefix(3);
  Result<Mesh> mesh = ext == ".obj"    ? detail::readObj(name, bytes)
                      : ext == ".ply"  ? detail::readPly(name, bytes)
                      : ext == ".off"  ? detail::readOff(name, bytes)
                      : ext == ".mesh" ? detail::readMedit(name, bytes)
                      : ext == ".msh"  ? detail::readGmsh(name, bytes)
                                       : detail::readStl(name, bytes);
  if (mesh && mesh->faceCount() == 0) return makeError(name + ": no faces");
  return mesh;
}

Result<Mesh> readTetGenFromMemory(const std::string& nodeName, std::string_view node,
                                  const std::string& eleName, std::string_view ele) {
  Result<Mesh> mesh = detail::readTetGen(nodeName, node, eleName, ele);
  if (mesh && mesh->faceCount() == 0) return makeError(eleName + ": no boundary faces");
  return mesh;
}

Result<Mesh> readMesh(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string ext = lowerExtension(path);
  if (!isReadable(ext)) return makeError(file + ": unknown mesh format " + kReadable);
  if (isTetGen(ext)) {
    const auto [nodePath, elePath] = tetGenPair(path);
    Result<std::string> node = readRegularFile(nodePath, kMaxMeshBytes);
    if (!node) return node.error();
    Result<std::string> ele = readRegularFile(elePath, kMaxMeshBytes);
    if (!ele) return ele.error();
    return readTetGenFromMemory(nodePath.string(), *node, elePath.string(), *ele);
  }
  Result<std::string> bytes = readRegularFile(path, kMaxMeshBytes);
  if (!bytes) return bytes.error();
  return readMeshFromMemory(file, *bytes);
}

Result<std::vector<OutputFile>> formatMeshFiles(const std::filesystem::path& path,
                                                const Mesh& mesh) {
  const std::string file = path.string();
  const std::string ext = lowerExtension(path);
  if (isTetGen(ext)) {
    if (!mesh.isVolume())
      return makeError(file + ": TetGen files hold tetrahedra, and this mesh has none");
    if (Result<void> writable = checkWritable(file, mesh); !writable) return writable.error();
    auto [nodePath, elePath] = tetGenPair(path);
    detail::TetGenText text = detail::formatTetGen(mesh);
    return std::vector<OutputFile>{{std::move(nodePath), std::move(text.node)},
                                   {std::move(elePath), std::move(text.ele)}};
  }
  Result<std::string> text = formatMesh(path, mesh);
  if (!text) return text.error();
  return std::vector<OutputFile>{{path, std::move(*text)}};
}

Result<std::string> formatMesh(const std::filesystem::path& path, const Mesh& mesh) {
  const std::string file = path.string();
  const std::string ext = lowerExtension(path);
  if (isTetGen(ext))
    return makeError(file + ": TetGen writes two files (.node and .ele): use formatMeshFiles");
  if (ext != ".obj" && ext != ".ply" && ext != ".mesh" && ext != ".msh")
    return makeError(file + ": cannot write this format " + kWritable);
  if (Result<void> writable = checkWritable(file, mesh); !writable) return writable.error();
  // A volume written to a surface format is its boundary surface, with every vertex.
  return ext == ".obj"    ? formatObj(mesh)
         : ext == ".ply"  ? formatPly(mesh)
         : ext == ".mesh" ? detail::formatMedit(mesh)
                          : detail::formatGmsh(mesh);
}

Result<void> writeMesh(const std::filesystem::path& path, const Mesh& mesh) {
  Result<std::vector<OutputFile>> files = formatMeshFiles(path, mesh);
  if (!files) return files.error();
  return writeFilesAtomically(*files);
}

}  // namespace arap
