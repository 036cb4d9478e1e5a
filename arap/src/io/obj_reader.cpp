// OBJ reading in two passes. tinyobjloader is lenient (a bad number reads as 0, an unknown index
// is skipped) and gives no line numbers, so a first pass checks every `v` and `f` line and stops
// at the first bad one. That pass also keeps the coordinates: tinyobjloader's own number parser
// does not round correctly, and a mesh written with round-trip digits must read back equal. The
// faces then come from tinyobjloader, cross-checked against the first pass.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <istream>
#include <streambuf>
#include <string>
#include <utility>
#include <vector>

#include <tiny_obj_loader.h>

#include "mesh_readers.hpp"
#include "text_scan.hpp"

namespace arap::detail {
namespace {

// The three kinds of index a face corner carries: v, vt, vn.
constexpr int kKinds = 3;
constexpr const char* kKindNames[kKinds] = {"vertex", "texture coordinate", "normal"};

struct ForwardReference {
  std::size_t line;
  long long index;  // 1-based, larger than the count of its kind when the line was read
};

struct ObjScan {
  std::vector<double> xyz;  // 3 per `v` line, in file order
  std::size_t corners = 0;  // face corners over all `f` lines
  std::size_t faceLines = 0;
};

class ObjScanner {
 public:
  explicit ObjScanner(const std::string& file) : file_(file) {}

  Result<ObjScan> scan(std::string_view text) {
    LineCursor cursor(text);
    std::string_view line;
    while (cursor.next(line)) {
      std::string_view rest = line;
      std::string_view keyword = nextToken(rest);
      bool ok = true;
      if (keyword == "v") {
        ok = scanVertex(rest, cursor.lineNumber());
      } else if (keyword == "f") {
        ok = scanFace(rest, cursor.lineNumber());
      } else if (keyword == "vt") {
        ++counts_[1];
      } else if (keyword == "vn") {
        ++counts_[2];
      }
      // Any other keyword (o, g, s, usemtl, l, ...) carries nothing a deformation needs.
      if (!ok) return makeError(std::move(error_));
    }
    if (!checkForwardReferences()) return makeError(std::move(error_));
    return std::move(scan_);
  }

 private:
  bool fail(std::size_t line, const std::string& what) {
    error_ = at(file_, line, what);
    return false;
  }

  bool scanVertex(std::string_view rest, std::size_t line) {
    int numbers = 0;
    for (std::string_view token = nextToken(rest); !token.empty(); token = nextToken(rest)) {
      double value = 0;
      if (!parseDouble(token, value))
        return fail(line, "bad number " + quoted(token) + " in vertex");
      if (!std::isfinite(value)) return fail(line, "non-finite coordinate " + quoted(token));
      // Beyond x y z come an optional w or a vertex colour, which are read and dropped.
      if (numbers < 3) scan_.xyz.push_back(value);
      ++numbers;
    }
    if (numbers < 3) {
      scan_.xyz.resize(scan_.xyz.size() - static_cast<std::size_t>(numbers));
      return fail(line, "vertex needs 3 coordinates, found " + std::to_string(numbers));
    }
    ++counts_[0];
    return true;
  }

  bool scanFace(std::string_view rest, std::size_t line) {
    std::size_t corners = 0;
    for (std::string_view token = nextToken(rest); !token.empty(); token = nextToken(rest)) {
      if (!scanCorner(token, line)) return false;
      ++corners;
    }
    if (corners < 3)
      return fail(line, "face needs at least 3 vertices, found " + std::to_string(corners));
    // tinyobjloader stores a polygon's size in a byte.
    if (corners > 255)
      return fail(line, "face has " + std::to_string(corners) + " vertices, at most 255 supported");
    scan_.corners += corners;
    ++scan_.faceLines;
    return true;
  }

  // One corner: "v", "v/vt", "v//vn" or "v/vt/vn".
  bool scanCorner(std::string_view token, std::size_t line) {
    std::string_view parts[kKinds];
    int partCount = 0;
    std::string_view rest = token;
    for (;;) {
      if (partCount == kKinds) return fail(line, "bad face corner " + quoted(token));
      std::size_t slash = rest.find('/');
      parts[partCount++] = rest.substr(0, slash);
      if (slash == std::string_view::npos) break;
      rest.remove_prefix(slash + 1);
    }
    for (int kind = 0; kind < partCount; ++kind) {
      // Only the texture slot may be empty, as in "v//vn".
      if (parts[kind].empty() && kind == 1 && partCount == 3) continue;
      long long index = 0;
      if (!parseInteger(parts[kind], index)) return fail(line, "bad face corner " + quoted(token));
      if (!checkIndex(kind, index, line)) return false;
    }
    return true;
  }

  // OBJ indices are 1-based; negative ones count back from the latest element of their kind.
  bool checkIndex(int kind, long long index, std::size_t line) {
    const auto count = static_cast<long long>(counts_[kind]);
    if (index == 0)
      return fail(line,
                  std::string(kKindNames[kind]) + " index 0 is not valid (indices start at 1)");
    // `index < -count`, not `-index > count`: negating LLONG_MIN overflows.
    if (index < 0 && index < -count)
      return fail(line, std::string(kKindNames[kind]) + " index " + std::to_string(index) +
                            " out of range (" + std::to_string(count) + " so far)");
    // A positive index may point at an element defined further down; settled at the end.
    if (index > count) forward_[kind].push_back({line, index});
    return true;
  }

  bool checkForwardReferences() {
    // Report the earliest offending line over all kinds.
    const ForwardReference* worst = nullptr;
    int worstKind = 0;
    for (int kind = 0; kind < kKinds; ++kind) {
      for (const ForwardReference& ref : forward_[kind]) {
        if (ref.index <= static_cast<long long>(counts_[kind])) continue;
        if (!worst || ref.line < worst->line) {
          worst = &ref;
          worstKind = kind;
        }
        break;
      }
    }
    if (!worst) return true;
    return fail(worst->line, std::string(kKindNames[worstKind]) + " index " +
                                 std::to_string(worst->index) + " out of range (" +
                                 std::to_string(counts_[worstKind]) + " in the file)");
  }

  const std::string& file_;
  ObjScan scan_;
  std::size_t counts_[kKinds] = {0, 0, 0};
  std::vector<ForwardReference> forward_[kKinds];
  std::string error_;
};

// Lets tinyobjloader read the bytes already in memory instead of opening the file again.
class MemoryBuffer : public std::streambuf {
 public:
  explicit MemoryBuffer(std::string_view text) {
    // The get area is only ever read; streambuf just wants non-const pointers.
    char* begin = const_cast<char*>(text.data());
    setg(begin, begin, begin + text.size());
  }
};

}  // namespace

Result<Mesh> readObj(const std::string& file, std::string_view text) {
  Result<ObjScan> scanned = ObjScanner(file).scan(text);
  if (!scanned) return scanned.error();
  const ObjScan& scan = *scanned;
  if (scan.faceLines == 0) return makeError(file + ": no faces");

  // Our scan splits tokens at \v and \f as well as at spaces and tabs; tinyobjloader does not,
  // and would read such a line differently. It gets them as spaces.
  std::string spaced;
  if (text.find_first_of("\v\f") != std::string_view::npos) {
    spaced.assign(text);
    std::replace_if(
        spaced.begin(), spaced.end(), [](char c) { return c == '\v' || c == '\f'; }, ' ');
    text = spaced;
  }
  MemoryBuffer buffer(text);
  std::istream stream(&buffer);
  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warnings;
  std::string errors;
  // No triangulation here: tinyobjloader's splits polygons its own way, ours are fans.
  if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warnings, &errors, &stream, nullptr,
                        /*triangulate=*/false)) {
    return makeError(file + ": " + errors.substr(0, errors.find('\n')));
  }

  const std::size_t vertexCount = scan.xyz.size() / 3;
  std::size_t corners = 0;
  for (const tinyobj::shape_t& shape : shapes) corners += shape.mesh.indices.size();
  if (attrib.vertices.size() / 3 != vertexCount || corners != scan.corners)
    return makeError(file + ": the OBJ could not be read consistently");

  std::vector<std::uint32_t> triangles;
  triangles.reserve(3 * (scan.corners - 2 * scan.faceLines));
  std::vector<std::uint32_t> polygon;
  for (const tinyobj::shape_t& shape : shapes) {
    std::size_t next = 0;
    for (unsigned char cornerCount : shape.mesh.num_face_vertices) {
      polygon.clear();
      for (std::size_t k = 0; k < cornerCount; ++k) {
        int index = shape.mesh.indices[next++].vertex_index;
        if (index < 0 || static_cast<std::size_t>(index) >= vertexCount)
          return makeError(file + ": the OBJ could not be read consistently");
        polygon.push_back(static_cast<std::uint32_t>(index));
      }
      appendFan(triangles, polygon.data(), polygon.size());
    }
  }
  return makeMesh(scan.xyz, triangles);
}

}  // namespace arap::detail
