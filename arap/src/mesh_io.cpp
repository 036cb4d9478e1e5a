// Choosing a reader by extension, STL through assimp, and writing OBJ / PLY atomically.
#include "arap/mesh_io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <unordered_map>
#include <vector>

#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "mesh_readers.hpp"

namespace arap {
namespace {

std::string lowerExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

std::string systemReason() {
  return std::strerror(errno);
}

Result<std::string> readWholeFile(const std::string& file) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return makeError(file + ": cannot open (" + systemReason() + ")");
  struct stat info {};
  if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
    ::close(fd);
    return makeError(file + ": not a regular file");
  }
  std::string bytes(static_cast<std::size_t>(info.st_size), '\0');
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t got = ::read(fd, bytes.data() + done, bytes.size() - done);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) {
      const std::string reason = systemReason();
      ::close(fd);
      return makeError(file + ": cannot read (" + reason + ")");
    }
    if (got == 0) break;  // the file shrank while being read
    done += static_cast<std::size_t>(got);
  }
  ::close(fd);
  bytes.resize(done);
  return bytes;
}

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

bool writeAll(int fd, std::string_view contents) {
  while (!contents.empty()) {
    const ssize_t put = ::write(fd, contents.data(), contents.size());
    if (put < 0 && errno == EINTR) continue;
    if (put <= 0) return false;
    contents.remove_prefix(static_cast<std::size_t>(put));
  }
  return true;
}

}  // namespace

namespace detail {

Result<Mesh> readStl(const std::string& file, std::string_view bytes) {
  Assimp::Importer importer;
  // No post-processing: JoinIdenticalVertices also compares the per-facet normals (so it would
  // not weld a smooth surface) and uses a tolerance; the weld below is by exact position.
  const aiScene* scene = importer.ReadFileFromMemory(bytes.data(), bytes.size(), 0, "stl");
  if (!scene) return makeError(file + ": " + importer.GetErrorString());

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

Result<Mesh> readMesh(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string ext = lowerExtension(path);
  if (ext != ".obj" && ext != ".ply" && ext != ".off" && ext != ".stl")
    return makeError(file + ": unknown mesh format (expected .obj, .ply, .off or .stl)");
  Result<std::string> bytes = readWholeFile(file);
  if (!bytes) return bytes.error();

  Result<Mesh> mesh = ext == ".obj"   ? detail::readObj(file, *bytes)
                      : ext == ".ply" ? detail::readPly(file, *bytes)
                      : ext == ".off" ? detail::readOff(file, *bytes)
                                      : detail::readStl(file, *bytes);
  if (mesh && mesh->faceCount() == 0) return makeError(file + ": no faces");
  return mesh;
}

Result<void> writeMesh(const std::filesystem::path& path, const Mesh& mesh) {
  const std::string file = path.string();
  const std::string ext = lowerExtension(path);
  if (ext != ".obj" && ext != ".ply")
    return makeError(file + ": cannot write this format (expected .obj or .ply)");
  if (Result<void> writable = checkWritable(file, mesh); !writable) return writable;
  return writeFileAtomically(path, ext == ".obj" ? formatObj(mesh) : formatPly(mesh));
}

Result<void> writeFileAtomically(const std::filesystem::path& path, std::string_view contents) {
  const std::string file = path.string();
  if (!path.has_filename()) return makeError(file + ": not a file name");
  // The temporary sits beside the destination because rename is atomic only within one file
  // system; the leading dot keeps it out of casual listings while it exists.
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : ".";
  std::filesystem::path temp;
  int fd = -1;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
    std::string name = path.filename().string();
    name.insert(0, 1, '.');
    name.append(".tmp-").append(std::to_string(::getpid())).append("-");
    name.append(std::to_string(counter++));
    temp = folder / name;
    fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST)
      return makeError(file + ": cannot write (" + systemReason() + ")");
  }
  if (fd < 0) return makeError(file + ": cannot create a temporary file beside it");

  // fsync before rename: otherwise a crash can leave the new name pointing at empty data.
  bool ok = writeAll(fd, contents) && ::fsync(fd) == 0;
  std::string reason = ok ? "" : systemReason();
  if (::close(fd) != 0 && ok) {
    ok = false;
    reason = systemReason();
  }
  if (ok && ::rename(temp.c_str(), path.c_str()) != 0) {
    ok = false;
    reason = systemReason();
  }
  if (!ok) {
    ::unlink(temp.c_str());
    return makeError(file + ": cannot write (" + reason + ")");
  }
  return {};
}

}  // namespace arap
