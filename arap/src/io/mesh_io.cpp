// Choosing a reader by extension, STL through assimp, and writing OBJ / PLY atomically.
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
#include <vector>

#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "mesh_readers.hpp"

namespace arap {

std::string lowerExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

namespace {

void appendNumber(std::string& out, double value) {
  // Shortest digits that read back to the same double.
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, value);
  out.append(text, result.ptr);
}

void appendNumber(std::string& out, std::uint64_t value) {
  char text[24];
  const auto result = std::to_chars(text, text + sizeof text, value);
  out.append(text, result.ptr);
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
  if (ext != ".obj" && ext != ".ply" && ext != ".off" && ext != ".stl")
    return makeError(name + ": unknown mesh format (expected .obj, .ply, .off or .stl)");
  // A UTF-8 byte-order mark would otherwise glue itself to the first keyword, and the first
  // `v` line of an OBJ would be skipped as an unknown one. (Binary STL has no text to mark.)
  constexpr std::string_view kByteOrderMark = "\xEF\xBB\xBF";
  if (ext != ".stl" && bytes.starts_with(kByteOrderMark)) bytes.remove_prefix(3);
  Result<Mesh> mesh = ext == ".obj"   ? detail::readObj(name, bytes)
                      : ext == ".ply" ? detail::readPly(name, bytes)
                      : ext == ".off" ? detail::readOff(name, bytes)
                                      : detail::readStl(name, bytes);
  if (mesh && mesh->faceCount() == 0) return makeError(name + ": no faces");
  return mesh;
}

Result<Mesh> readMesh(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string ext = lowerExtension(path);
  if (ext != ".obj" && ext != ".ply" && ext != ".off" && ext != ".stl")
    return makeError(file + ": unknown mesh format (expected .obj, .ply, .off or .stl)");
  Result<std::string> bytes = readRegularFile(path, kMaxMeshBytes);
  if (!bytes) return bytes.error();
  return readMeshFromMemory(file, *bytes);
}

Result<std::string> formatMesh(const std::filesystem::path& path, const Mesh& mesh) {
  const std::string file = path.string();
  const std::string ext = lowerExtension(path);
  if (ext != ".obj" && ext != ".ply")
    return makeError(file + ": cannot write this format (expected .obj or .ply)");
  if (Result<void> writable = checkWritable(file, mesh); !writable) return writable.error();
  return ext == ".obj" ? formatObj(mesh) : formatPly(mesh);
}

Result<void> writeMesh(const std::filesystem::path& path, const Mesh& mesh) {
  Result<std::string> text = formatMesh(path, mesh);
  if (!text) return text.error();
  return writeFileAtomically(path, *text);
}

}  // namespace arap
