// OFF reading. Read here rather than through assimp: assimp keeps coordinates in float and
// silently clamps an out-of-range face index to the last vertex, where we want the exact values
// and an error naming the line.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "mesh_readers.hpp"
#include "text_scan.hpp"

namespace arap::detail {
namespace {

// The header keyword, optionally prefixed by the letters of per-vertex extras (ST, C, N, 4).
bool isOffKeyword(std::string_view token) {
  if (token.size() < 3 || token.substr(token.size() - 3) != "OFF") return false;
  return token.substr(0, token.size() - 3).find_first_not_of("STCN4") == std::string_view::npos;
}

class OffReader {
 public:
  OffReader(const std::string& file, std::string_view text)
      : file_(file), text_(text), cursor_(text) {}

  Result<Mesh> read() {
    std::string_view rest;
    if (!nextRecord(rest)) return makeError(file_ + ": empty file");
    std::string_view first = rest;
    if (isOffKeyword(nextToken(first))) {
      rest = first;
      // The counts may follow on the same line or on the next one.
      std::string_view probe = rest;
      if (nextToken(probe).empty() && !nextRecord(rest))
        return makeError(file_ + ": missing vertex and face counts");
    }
    long long counts[2] = {0, 0};
    for (int k = 0; k < 2; ++k) {
      std::string_view token = nextToken(rest);
      if (!parseInteger(token, counts[k]) || counts[k] < 0)
        return fail("expected vertex and face counts, found " + quoted(token));
    }
    const auto vertexCount = static_cast<std::size_t>(counts[0]);
    const auto faceCount = static_cast<std::size_t>(counts[1]);
    // The third count (edges) is optional and unused.

    std::vector<double> xyz;
    // The counts are only claims: reserve no more than the file's bytes could hold.
    xyz.reserve(3 * std::min(vertexCount, text_.size() / 6));
    for (std::size_t v = 0; v < vertexCount; ++v) {
      if (!nextRecord(rest))
        return makeError(file_ + ": file ends after " + std::to_string(v) + " of " +
                         std::to_string(vertexCount) + " vertices");
      for (int axis = 0; axis < 3; ++axis) {
        std::string_view token = nextToken(rest);
        double value = 0;
        if (token.empty()) return fail("vertex needs 3 coordinates");
        if (!parseDouble(token, value)) return fail("bad number " + quoted(token) + " in vertex");
        if (!std::isfinite(value)) return fail("non-finite coordinate " + quoted(token));
        xyz.push_back(value);
      }
    }

    std::vector<std::uint32_t> triangles;
    triangles.reserve(3 * std::min(faceCount, text_.size() / 8));
    std::vector<std::uint32_t> polygon;
    for (std::size_t f = 0; f < faceCount; ++f) {
      if (!nextRecord(rest))
        return makeError(file_ + ": file ends after " + std::to_string(f) + " of " +
                         std::to_string(faceCount) + " faces");
      std::string_view token = nextToken(rest);
      long long corners = 0;
      if (!parseInteger(token, corners)) return fail("bad face size " + quoted(token));
      if (corners < 3)
        return fail("face needs at least 3 vertices, found " + std::to_string(corners));
      polygon.clear();
      for (long long k = 0; k < corners; ++k) {
        token = nextToken(rest);
        long long index = 0;
        if (token.empty())
          return fail("face lists fewer than " + std::to_string(corners) + " vertices");
        if (!parseInteger(token, index)) return fail("bad face index " + quoted(token));
        if (index < 0 || static_cast<std::size_t>(index) >= vertexCount)
          return fail("vertex index " + std::to_string(index) + " out of range (" +
                      std::to_string(vertexCount) + " vertices)");
        polygon.push_back(static_cast<std::uint32_t>(index));
      }
      // Anything after the indices is a face colour.
      appendFan(triangles, polygon.data(), polygon.size());
    }
    if (triangles.empty()) return makeError(file_ + ": no faces");
    return makeMesh(xyz, triangles);
  }

 private:
  // The next line that is neither blank nor a comment.
  bool nextRecord(std::string_view& rest) {
    std::string_view line;
    while (cursor_.next(line)) {
      std::string_view probe = line;
      std::string_view token = nextToken(probe);
      if (!token.empty() && token[0] != '#') {
        rest = line;
        return true;
      }
    }
    return false;
  }

  Error fail(const std::string& what) const {
    return makeError(at(file_, cursor_.lineNumber(), what));
  }

  const std::string& file_;
  std::string_view text_;
  LineCursor cursor_;
};

}  // namespace

Result<Mesh> readOff(const std::string& file, std::string_view text) {
  return OffReader(file, text).read();
}

}  // namespace arap::detail
