// Gmsh's ASCII .msh, formats 2.2 and 4.1: sections between $Name and $EndName, one record per
// line. Nodes carry tags that need not be consecutive; vertices are numbered in the order the
// nodes appear. Tetrahedra (type 4, or the corners of type 11) make a volume; without any, the
// triangles (type 2, or the corners of type 9) make a surface; other elements are skipped.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <unordered_map>
#include <vector>

#include "mesh_readers.hpp"
#include "record_scan.hpp"

namespace arap::detail {
namespace {

// Gmsh element types read here, and the corners they contribute.
constexpr int kTriangle = 2, kTetrahedron = 4, kTriangle6 = 9, kTetrahedron10 = 11;

class GmshReader {
 public:
  GmshReader(const std::string& file, std::string_view text)
      : file_(file), text_(text), records_(text, '\0') {}

  Result<Mesh> read() {
    std::string_view record;
    if (!records_.nextRecord(record)) return makeError(file_ + ": empty file");
    if (sectionName(record) != "MeshFormat")
      return fail("expected $MeshFormat, found " + quoted(nextToken(record)));
    if (Result<void> ok = readFormat(); !ok) return ok.error();
    bool sawNodes = false;
    while (records_.nextRecord(record)) {
      const std::string_view name = sectionName(record);
      if (name.empty())
        return fail("expected a section ($Name), found " + quoted(nextToken(record)));
      Result<void> ok = {};
      if (name == "Nodes") {
        if (sawNodes) return fail("a second $Nodes section");
        sawNodes = true;
        ok = version4_ ? readNodes4() : readNodes2();
      } else if (name == "Elements") {
        if (!sawNodes) return fail("$Elements before $Nodes");
        ok = version4_ ? readElements4() : readElements2();
      } else {
        if (Result<void> skipped = skipSection(name); !skipped) return skipped.error();
        continue;  // skipSection consumed the $End line
      }
      if (!ok) return ok.error();
      if (Result<void> end = expectEnd(name); !end) return end.error();
    }
    if (!sawNodes) return makeError(file_ + ": no $Nodes section");
    return makeMesh(xyz_, tets_.empty() ? triangles_ : std::vector<std::uint32_t>{}, tets_);
  }

 private:
  static std::string_view sectionName(std::string_view record) {
    std::string_view token = nextToken(record);
    if (token.size() < 2 || token[0] != '$') return {};
    return token.substr(1);
  }

  Result<void> readFormat() {
    std::string_view rest;
    if (!records_.nextRecord(rest)) return makeError(file_ + ": file ends inside $MeshFormat");
    const std::string_view version = nextToken(rest);
    long long fileType = 0;
    if (!parseInteger(nextToken(rest), fileType))
      return fail("expected 'version file-type data-size' in $MeshFormat");
    if (version == "4.1") {
      version4_ = true;
    } else if (version != "2.2" && version != "2" && version != "2.0" && version != "2.1") {
      return fail("Gmsh format " + quoted(version) + " is not read (2.2 or 4.1 are)");
    }
    if (fileType != 0) return fail("binary .msh is not read (save it as ASCII)");
    return expectEnd("MeshFormat");
  }

  Result<void> expectEnd(std::string_view name) {
    std::string_view record;
    const std::string end = "End" + std::string(name);
    if (!records_.nextRecord(record)) return makeError(file_ + ": file ends before $" + end);
    if (sectionName(record) != end)
      return fail("expected $" + end + ", found " + quoted(nextToken(record)) +
                  " (the section holds more than its count says)");
    return {};
  }

  Result<void> skipSection(std::string_view name) {
    const std::string end = "End" + std::string(name);
    const std::size_t start = records_.lineNumber();
    std::string_view record;
    while (records_.nextRecord(record))
      if (sectionName(record) == end) return {};
    // The name comes from the file: shown clipped, as every token in a message is.
    return makeError(
        at(file_, start,
           "section " + quoted("$" + std::string(name)) + " has no " + quoted("$" + end)));
  }

  // The next record of a section, which must be there.
  Result<void> record(std::string_view& rest, const char* what) {
    if (!records_.nextRecord(rest))
      return makeError(file_ + ": file ends inside the " + std::string(what));
    if (!sectionName(rest).empty())
      return fail(quoted(nextToken(rest)) + " inside the " + what +
                  " (it holds fewer entries than its counts say)");
    return {};
  }

  Result<void> integers(std::string_view& rest, std::initializer_list<long long*> values,
                        const char* what) {
    for (long long* value : values) {
      std::string_view token = nextToken(rest);
      if (token.empty()) return fail(std::string("too few numbers in ") + what);
      if (!parseInteger(token, *value)) return fail("bad integer " + quoted(token) + " in " + what);
    }
    return {};
  }

  Result<void> coordinates(std::string_view& rest) {
    for (int axis = 0; axis < 3; ++axis) {
      std::string_view token = nextToken(rest);
      double value = 0;
      if (token.empty()) return fail("node needs 3 coordinates");
      if (!parseDouble(token, value)) return fail("bad number " + quoted(token) + " in node");
      if (!std::isfinite(value)) return fail("non-finite coordinate " + quoted(token));
      xyz_.push_back(value);
    }
    return {};
  }

  Result<void> addNode(long long tag) {
    const auto index = static_cast<std::uint32_t>(indexOf_.size());
    if (!indexOf_.try_emplace(tag, index).second)
      return fail("node tag " + std::to_string(tag) + " appears twice");
    return {};
  }

  Result<void> checkCount(long long count, const char* what) {
    if (count < 0) return fail(std::string("negative ") + what);
    return {};
  }

  // One element's corners (the first `corners` node tags on `rest`).
  Result<void> addElement(int type, std::string_view& rest) {
    const bool tet = type == kTetrahedron || type == kTetrahedron10;
    const bool triangle = type == kTriangle || type == kTriangle6;
    if (!tet && !triangle) return {};
    std::vector<std::uint32_t>& out = tet ? tets_ : triangles_;
    for (int k = 0; k < (tet ? 4 : 3); ++k) {
      long long tag = 0;
      if (Result<void> ok = integers(rest, {&tag}, "element"); !ok) return ok;
      const auto it = indexOf_.find(tag);
      if (it == indexOf_.end())
        return fail("element names node " + std::to_string(tag) + ", which $Nodes does not list");
      out.push_back(it->second);
    }
    return {};
  }

  Result<void> readNodes2() {
    std::string_view rest;
    long long count = 0;
    if (Result<void> ok = record(rest, "$Nodes section"); !ok) return ok;
    if (Result<void> ok = integers(rest, {&count}, "the node count"); !ok) return ok;
    if (Result<void> ok = checkCount(count, "node count"); !ok) return ok;
    reserve(count);
    for (long long v = 0; v < count; ++v) {
      if (Result<void> ok = record(rest, "$Nodes section"); !ok) return ok;
      long long tag = 0;
      if (Result<void> ok = integers(rest, {&tag}, "node"); !ok) return ok;
      if (Result<void> ok = addNode(tag); !ok) return ok;
      if (Result<void> ok = coordinates(rest); !ok) return ok;
    }
    return {};
  }

  Result<void> readElements2() {
    std::string_view rest;
    long long count = 0;
    if (Result<void> ok = record(rest, "$Elements section"); !ok) return ok;
    if (Result<void> ok = integers(rest, {&count}, "the element count"); !ok) return ok;
    if (Result<void> ok = checkCount(count, "element count"); !ok) return ok;
    for (long long e = 0; e < count; ++e) {
      if (Result<void> ok = record(rest, "$Elements section"); !ok) return ok;
      long long tag = 0, type = 0, tagCount = 0;
      if (Result<void> ok = integers(rest, {&tag, &type, &tagCount}, "element"); !ok) return ok;
      if (tagCount < 0) return fail("negative tag count in element");
      for (long long k = 0; k < tagCount; ++k)
        if (nextToken(rest).empty()) return fail("element lists fewer tags than it says");
      if (Result<void> ok = addElement(static_cast<int>(type), rest); !ok) return ok;
    }
    return {};
  }

  Result<void> readNodes4() {
    std::string_view rest;
    long long blocks = 0, count = 0, minTag = 0, maxTag = 0;
    if (Result<void> ok = record(rest, "$Nodes section"); !ok) return ok;
    if (Result<void> ok = integers(rest, {&blocks, &count, &minTag, &maxTag}, "the $Nodes header");
        !ok)
      return ok;
    if (Result<void> ok = checkCount(count, "node count"); !ok) return ok;
    reserve(count);
    for (long long b = 0; b < blocks; ++b) {
      long long dim = 0, entity = 0, parametric = 0, inBlock = 0;
      if (Result<void> ok = record(rest, "$Nodes section"); !ok) return ok;
      if (Result<void> ok = integers(rest, {&dim, &entity, &parametric, &inBlock}, "a node block");
          !ok)
        return ok;
      if (Result<void> ok = checkCount(inBlock, "node count in a block"); !ok) return ok;
      // A block lists its tags, one a line, then their coordinates (x y z, then any parametric
      // coordinates, which are skipped).
      for (long long v = 0; v < inBlock; ++v) {
        long long tag = 0;
        if (Result<void> ok = record(rest, "$Nodes section"); !ok) return ok;
        if (Result<void> ok = integers(rest, {&tag}, "node tags"); !ok) return ok;
        if (Result<void> ok = addNode(tag); !ok) return ok;
      }
      for (long long v = 0; v < inBlock; ++v) {
        if (Result<void> ok = record(rest, "$Nodes section"); !ok) return ok;
        if (Result<void> ok = coordinates(rest); !ok) return ok;
      }
    }
    if (static_cast<long long>(indexOf_.size()) != count)
      return fail("the $Nodes header says " + std::to_string(count) + " nodes, its blocks hold " +
                  std::to_string(indexOf_.size()));
    return {};
  }

  Result<void> readElements4() {
    std::string_view rest;
    long long blocks = 0, count = 0, minTag = 0, maxTag = 0;
    if (Result<void> ok = record(rest, "$Elements section"); !ok) return ok;
    if (Result<void> ok =
            integers(rest, {&blocks, &count, &minTag, &maxTag}, "the $Elements header");
        !ok)
      return ok;
    if (Result<void> ok = checkCount(count, "element count"); !ok) return ok;
    long long seen = 0;
    for (long long b = 0; b < blocks; ++b) {
      long long dim = 0, entity = 0, type = 0, inBlock = 0;
      if (Result<void> ok = record(rest, "$Elements section"); !ok) return ok;
      if (Result<void> ok = integers(rest, {&dim, &entity, &type, &inBlock}, "an element block");
          !ok)
        return ok;
      if (Result<void> ok = checkCount(inBlock, "element count in a block"); !ok) return ok;
      for (long long e = 0; e < inBlock; ++e, ++seen) {
        long long tag = 0;
        if (Result<void> ok = record(rest, "$Elements section"); !ok) return ok;
        if (Result<void> ok = integers(rest, {&tag}, "element"); !ok) return ok;
        if (Result<void> ok = addElement(static_cast<int>(type), rest); !ok) return ok;
      }
    }
    if (seen != count)
      return fail("the $Elements header says " + std::to_string(count) +
                  " elements, its blocks hold " + std::to_string(seen));
    return {};
  }

  void reserve(long long count) {
    xyz_.reserve(3 * std::min(static_cast<std::size_t>(count), text_.size() / 8));
  }

  Error fail(const std::string& what) const { return makeError(at(file_, records_, what)); }

  const std::string& file_;
  std::string_view text_;
  RecordCursor records_;
  bool version4_ = false;
  std::unordered_map<long long, std::uint32_t> indexOf_;
  std::vector<double> xyz_;
  std::vector<std::uint32_t> triangles_, tets_;
};

}  // namespace

Result<Mesh> readGmsh(const std::string& file, std::string_view text) {
  return GmshReader(file, text).read();
}

}  // namespace arap::detail
