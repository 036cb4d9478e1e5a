// Medit ASCII .mesh (the format of medit, mmg, TetGen's -g and Gmsh's .mesh export): a stream of
// keywords, each followed by a count and that many entries, every entry ending in a reference
// number. Tokens may break across lines anywhere, so the reader walks a token stream.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "mesh_readers.hpp"
#include "record_scan.hpp"

namespace arap::detail {
namespace {

std::string lower(std::string_view token) {
  std::string out(token);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

// Sections read only to be skipped, with the number of tokens in each entry (beyond the ones
// that depend on the dimension, which `perDimension` adds).
struct SkippedSection {
  const char* name;
  int tokens;
  bool perDimension;
};
constexpr SkippedSection kSkipped[] = {
    {"edges", 3, false},
    {"quadrilaterals", 5, false},
    {"hexahedra", 9, false},
    {"prisms", 7, false},
    {"pyramids", 6, false},
    {"corners", 1, false},
    {"ridges", 1, false},
    {"requiredvertices", 1, false},
    {"requirededges", 1, false},
    {"requiredtriangles", 1, false},
    {"requiredtetrahedra", 1, false},
    {"requiredquadrilaterals", 1, false},
    {"normals", 0, true},
    {"tangents", 0, true},
    {"normalatvertices", 2, false},
    {"normalattrianglevertices", 3, false},
    {"tangentatedgevertices", 3, false},
};

class MeditReader {
 public:
  MeditReader(const std::string& file, std::string_view text)
      : file_(file), text_(text), tokens_(text, '#') {}

  Result<Mesh> read() {
    std::string_view token;
    if (!tokens_.nextToken(token)) return makeError(file_ + ": empty file");
    if (lower(token) != "meshversionformatted")
      return fail("expected MeshVersionFormatted, found " + quoted(token) +
                  " (only ASCII .mesh is read; binary is .meshb)");
    long long version = 0;
    if (Result<void> ok = count("version", version); !ok) return ok.error();
    do {
      const std::string keyword = lower(token);
      Result<void> ok = keyword == "meshversionformatted" ? Result<void>{}
                        : keyword == "dimension"          ? readDimension()
                        : keyword == "vertices"           ? readVertices()
                        : keyword == "triangles"          ? readElements(3, triangles_, "triangles")
                        : keyword == "tetrahedra"         ? readElements(4, tets_, "tetrahedra")
                        : keyword == "end"                ? Result<void>{}
                                                          : skipSection(token);
      if (!ok) return ok.error();
      if (keyword == "end") break;
    } while (tokens_.nextToken(token));
    if (!sawVertices_) return makeError(file_ + ": no Vertices section");
    return makeMesh(xyz_, triangles_, tets_);
  }

 private:
  // The count (or number) after a keyword: a non-negative integer.
  Result<void> count(const char* what, long long& value) {
    std::string_view token;
    if (!tokens_.nextToken(token)) return makeError(file_ + ": file ends before the " + what);
    if (!parseInteger(token, value) || value < 0)
      return fail(std::string("expected the ") + what + ", found " + quoted(token));
    return {};
  }

  Result<void> readDimension() {
    long long dimension = 0;
    if (Result<void> ok = count("dimension", dimension); !ok) return ok;
    if (dimension != 2 && dimension != 3)
      return fail("Dimension " + std::to_string(dimension) + " (expected 2 or 3)");
    if (sawVertices_) return fail("Dimension after Vertices");
    dimension_ = static_cast<int>(dimension);
    return {};
  }

  Result<void> readVertices() {
    if (sawVertices_) return fail("a second Vertices section");
    sawVertices_ = true;
    long long n = 0;
    if (Result<void> ok = count("vertex count", n); !ok) return ok;
    // The count is only a claim: reserve no more than the file's bytes could hold.
    xyz_.reserve(3 * std::min(static_cast<std::size_t>(n), text_.size() / 8));
    for (long long v = 0; v < n; ++v) {
      for (int axis = 0; axis < dimension_; ++axis) {
        double value = 0;
        if (Result<void> ok = number(v, n, "vertices", value); !ok) return ok;
        xyz_.push_back(value);
      }
      if (dimension_ == 2) xyz_.push_back(0.0);
      if (Result<void> ok = reference(v, n, "vertices"); !ok) return ok;
    }
    return {};
  }

  Result<void> readElements(int corners, std::vector<std::uint32_t>& out, const char* what) {
    if (!sawVertices_) return fail(std::string("a ") + what + " section before Vertices");
    long long n = 0;
    if (Result<void> ok = count("element count", n); !ok) return ok;
    const std::size_t vertexCount = xyz_.size() / 3;
    out.reserve(out.size() + static_cast<std::size_t>(corners) *
                                 std::min(static_cast<std::size_t>(n), text_.size() / 8));
    for (long long e = 0; e < n; ++e) {
      for (int k = 0; k < corners; ++k) {
        long long index = 0;
        if (Result<void> ok = integer(e, n, what, index); !ok) return ok;
        // Medit counts vertices from 1.
        if (index < 1 || static_cast<std::size_t>(index) > vertexCount)
          return fail("vertex index " + std::to_string(index) + " out of range (" +
                      std::to_string(vertexCount) + " vertices, numbered from 1)");
        out.push_back(static_cast<std::uint32_t>(index - 1));
      }
      if (Result<void> ok = reference(e, n, what); !ok) return ok;
    }
    return {};
  }

  Result<void> skipSection(std::string_view keyword) {
    const std::string name = lower(keyword);
    const auto* section = std::find_if(std::begin(kSkipped), std::end(kSkipped),
                                       [&](const SkippedSection& s) { return name == s.name; });
    if (section == std::end(kSkipped)) return fail("unknown keyword " + quoted(keyword));
    long long n = 0;
    if (Result<void> ok = count("entry count", n); !ok) return ok;
    // Counted per token, not per entry × tokens, which could overflow for a claimed count.
    const long long perEntry = section->tokens + (section->perDimension ? dimension_ : 0);
    std::string_view token;
    for (long long e = 0; e < n; ++e)
      for (long long k = 0; k < perEntry; ++k)
        if (!tokens_.nextToken(token))
          return makeError(file_ + ": file ends inside the " + std::string(keyword) + " section");
    return {};
  }

  // One token of entry `e` (of `n`) of a section: it must be there.
  Result<void> entryToken(long long e, long long n, const char* what, std::string_view& token) {
    if (!tokens_.nextToken(token))
      return makeError(file_ + ": file ends after " + std::to_string(e) + " of " +
                       std::to_string(n) + " " + what);
    return {};
  }

  Result<void> number(long long e, long long n, const char* what, double& value) {
    std::string_view token;
    if (Result<void> ok = entryToken(e, n, what, token); !ok) return ok;
    if (!parseDouble(token, value))
      return fail("bad number " + quoted(token) + " in entry " + std::to_string(e + 1) + " of " +
                  std::to_string(n) + " " + what);
    if (!std::isfinite(value)) return fail("non-finite coordinate " + quoted(token));
    return {};
  }

  Result<void> integer(long long e, long long n, const char* what, long long& value) {
    std::string_view token;
    if (Result<void> ok = entryToken(e, n, what, token); !ok) return ok;
    if (!parseInteger(token, value))
      return fail("bad index " + quoted(token) + " in entry " + std::to_string(e + 1) + " of " +
                  std::to_string(n) + " " + what);
    return {};
  }

  // The reference number closing every entry (a label we do not use).
  Result<void> reference(long long e, long long n, const char* what) {
    long long ignored = 0;
    return integer(e, n, what, ignored);
  }

  Error fail(const std::string& what) const { return makeError(at(file_, tokens_, what)); }

  const std::string& file_;
  std::string_view text_;
  RecordCursor tokens_;
  int dimension_ = 3;
  bool sawVertices_ = false;
  std::vector<double> xyz_;
  std::vector<std::uint32_t> triangles_, tets_;
};

}  // namespace

Result<Mesh> readMedit(const std::string& file, std::string_view text) {
  return MeditReader(file, text).read();
}

}  // namespace arap::detail
