// TetGen's .node and .ele: one record per line, '#' comments, a header line of counts. Points
// are numbered consecutively from 0 or 1 (the first point's number decides), and the .ele's
// corner indices use the same numbers. Attributes and boundary markers are skipped.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "mesh_readers.hpp"
#include "record_scan.hpp"

namespace arap::detail {
namespace {

// A header's or record's integer fields, in order, or the message saying which is missing.
Result<void> integers(const std::string& file, const RecordCursor& cursor, std::string_view& rest,
                      std::initializer_list<std::pair<const char*, long long*>> fields) {
  for (const auto& [name, value] : fields) {
    std::string_view token = nextToken(rest);
    if (token.empty()) return makeError(at(file, cursor, std::string("missing ") + name));
    if (!parseInteger(token, *value))
      return makeError(at(file, cursor, std::string("bad ") + name + " " + quoted(token)));
  }
  return {};
}

struct Points {
  std::vector<double> xyz;
  long long first = 0;  // the number of the first point: 0 or 1
};

Result<Points> readNode(const std::string& file, std::string_view text) {
  RecordCursor cursor(text, '#');
  std::string_view rest;
  if (!cursor.nextRecord(rest)) return makeError(file + ": empty file");
  long long count = 0, dimension = 0, attributes = 0, markers = 0;
  if (Result<void> ok = integers(file, cursor, rest, {{"point count", &count}}); !ok)
    return ok.error();
  // TetGen allows the other header fields to be left out (3, 0, 0).
  dimension = 3;
  if (std::string_view probe = rest; !nextToken(probe).empty()) {
    if (Result<void> ok = integers(file, cursor, rest,
                                   {{"dimension", &dimension},
                                    {"attribute count", &attributes},
                                    {"boundary marker flag", &markers}});
        !ok)
      return ok.error();
  }
  if (count <= 0)
    return makeError(
        at(file, cursor, "no points (a point count of " + std::to_string(count) + ")"));
  if (dimension != 3)
    return makeError(at(file, cursor, "dimension " + std::to_string(dimension) + " (expected 3)"));
  // No more attributes than the line could hold (a claimed count must not overflow below).
  if (attributes < 0 || attributes > static_cast<long long>(text.size()) || markers < 0 ||
      markers > 1)
    return makeError(at(file, cursor, "bad attribute count or boundary marker flag"));

  Points points;
  points.xyz.reserve(3 * std::min(static_cast<std::size_t>(count), text.size() / 8));
  for (long long v = 0; v < count; ++v) {
    if (!cursor.nextRecord(rest))
      return makeError(file + ": file ends after " + std::to_string(v) + " of " +
                       std::to_string(count) + " points");
    long long number = 0;
    if (Result<void> ok = integers(file, cursor, rest, {{"point number", &number}}); !ok)
      return ok.error();
    if (v == 0) {
      if (number != 0 && number != 1)
        return makeError(
            at(file, cursor,
               "the first point is numbered " + std::to_string(number) + " (expected 0 or 1)"));
      points.first = number;
    } else if (number != points.first + v) {
      return makeError(at(file, cursor,
                          "point number " + std::to_string(number) + ", expected " +
                              std::to_string(points.first + v) + " (numbers run consecutively)"));
    }
    for (int axis = 0; axis < 3; ++axis) {
      std::string_view token = nextToken(rest);
      double value = 0;
      if (token.empty()) return makeError(at(file, cursor, "point needs 3 coordinates"));
      if (!parseDouble(token, value))
        return makeError(at(file, cursor, "bad number " + quoted(token) + " in point"));
      if (!std::isfinite(value))
        return makeError(at(file, cursor, "non-finite coordinate " + quoted(token)));
      points.xyz.push_back(value);
    }
    for (long long k = 0; k < attributes + markers; ++k)
      if (nextToken(rest).empty())
        return makeError(at(file, cursor,
                            "point lists fewer than its " + std::to_string(attributes) +
                                " attributes and " + std::to_string(markers) + " boundary marker"));
  }
  return points;
}

Result<std::vector<std::uint32_t>> readEle(const std::string& file, std::string_view text,
                                           const Points& points) {
  RecordCursor cursor(text, '#');
  std::string_view rest;
  if (!cursor.nextRecord(rest)) return makeError(file + ": empty file");
  long long count = 0, corners = 4, attributes = 0;
  if (Result<void> ok = integers(file, cursor, rest, {{"tetrahedron count", &count}}); !ok)
    return ok.error();
  if (std::string_view probe = rest; !nextToken(probe).empty()) {
    if (Result<void> ok =
            integers(file, cursor, rest,
                     {{"nodes per tetrahedron", &corners}, {"attribute count", &attributes}});
        !ok)
      return ok.error();
  }
  if (count < 0) return makeError(at(file, cursor, "negative tetrahedron count"));
  // Second-order tetrahedra list their 4 corners first, then the 6 edge midpoints.
  if (corners != 4 && corners != 10)
    return makeError(
        at(file, cursor, std::to_string(corners) + " nodes per tetrahedron (expected 4 or 10)"));

  const std::size_t vertexCount = points.xyz.size() / 3;
  std::vector<std::uint32_t> tets;
  tets.reserve(4 * std::min(static_cast<std::size_t>(count), text.size() / 8));
  for (long long t = 0; t < count; ++t) {
    if (!cursor.nextRecord(rest))
      return makeError(file + ": file ends after " + std::to_string(t) + " of " +
                       std::to_string(count) + " tetrahedra");
    long long number = 0;
    if (Result<void> ok = integers(file, cursor, rest, {{"tetrahedron number", &number}}); !ok)
      return ok.error();
    for (long long k = 0; k < corners; ++k) {
      long long index = 0;
      if (Result<void> ok = integers(file, cursor, rest, {{"corner index", &index}}); !ok)
        return ok.error();
      const long long local = index - points.first;
      if (local < 0 || static_cast<std::size_t>(local) >= vertexCount)
        return makeError(at(file, cursor,
                            "point index " + std::to_string(index) + " out of range (" +
                                std::to_string(vertexCount) + " points, numbered from " +
                                std::to_string(points.first) + ")"));
      if (k < 4) tets.push_back(static_cast<std::uint32_t>(local));
    }
    // What follows the corners is the tetrahedron's attributes.
  }
  return tets;
}

}  // namespace

Result<Mesh> readTetGen(const std::string& nodeFile, std::string_view node,
                        const std::string& eleFile, std::string_view ele) {
  Result<Points> points = readNode(nodeFile, node);
  if (!points) return points.error();
  Result<std::vector<std::uint32_t>> tets = readEle(eleFile, ele, *points);
  if (!tets) return tets.error();
  if (tets->empty()) return makeError(eleFile + ": no tetrahedra");
  return makeMesh(points->xyz, {}, *tets);
}

}  // namespace arap::detail
