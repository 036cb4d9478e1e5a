// PLY reading (ASCII and binary, either byte order). Read here rather than through assimp, whose
// Debian build keeps coordinates in float: a mesh written as PLY doubles must read back equal.
// Only the `vertex` element's x, y, z and the `face` element's index list are kept; every other
// element and property is read past.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "mesh_readers.hpp"
#include "text_scan.hpp"

namespace arap::detail {
namespace {

// Properties per element; real files have a handful.
constexpr std::size_t kMaxProperties = 64;

enum class PlyType : std::uint8_t { int8, uint8, int16, uint16, int32, uint32, float32, float64 };
enum class PlyFormat : std::uint8_t { ascii, binaryLittleEndian, binaryBigEndian };

bool parseType(std::string_view name, PlyType& type) {
  struct Named {
    std::string_view name;
    PlyType type;
  };
  static constexpr Named kTypes[] = {
      {"char", PlyType::int8},      {"int8", PlyType::int8},       {"uchar", PlyType::uint8},
      {"uint8", PlyType::uint8},    {"short", PlyType::int16},     {"int16", PlyType::int16},
      {"ushort", PlyType::uint16},  {"uint16", PlyType::uint16},   {"int", PlyType::int32},
      {"int32", PlyType::int32},    {"uint", PlyType::uint32},     {"uint32", PlyType::uint32},
      {"float", PlyType::float32},  {"float32", PlyType::float32}, {"double", PlyType::float64},
      {"float64", PlyType::float64}};
  for (const Named& named : kTypes) {
    if (named.name == name) {
      type = named.type;
      return true;
    }
  }
  return false;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::float32;  // the item type for a list
  bool isList = false;
  PlyType countType = PlyType::uint8;
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::ascii;
  std::vector<PlyElement> elements;
  std::size_t dataOffset = 0;  // first byte after "end_header\n"
  std::size_t lines = 0;       // header lines, so that ASCII data lines number on from them
};

Result<PlyHeader> readHeader(const std::string& file, std::string_view bytes) {
  LineCursor cursor(bytes);
  std::string_view line;
  if (!cursor.next(line) || line != "ply") return makeError(at(file, 1, "not a PLY file"));
  PlyHeader header;
  bool haveFormat = false;
  while (cursor.next(line)) {
    const std::size_t number = cursor.lineNumber();
    std::string_view rest = line;
    std::string_view keyword = nextToken(rest);
    if (keyword == "end_header") {
      if (!haveFormat) return makeError(at(file, number, "no 'format' line before end_header"));
      header.dataOffset = cursor.offset();
      header.lines = number;
      return header;
    }
    if (keyword == "format") {
      std::string_view name = nextToken(rest);
      if (name == "ascii") {
        header.format = PlyFormat::ascii;
      } else if (name == "binary_little_endian") {
        header.format = PlyFormat::binaryLittleEndian;
      } else if (name == "binary_big_endian") {
        header.format = PlyFormat::binaryBigEndian;
      } else {
        return makeError(at(file, number, "unknown PLY format " + quoted(name)));
      }
      haveFormat = true;
    } else if (keyword == "element") {
      PlyElement element;
      element.name = std::string(nextToken(rest));
      std::string_view countToken = nextToken(rest);
      long long count = 0;
      if (element.name.empty() || !parseInteger(countToken, count) || count < 0)
        return makeError(at(file, number, "malformed element line"));
      element.count = static_cast<std::size_t>(count);
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      if (header.elements.empty())
        return makeError(at(file, number, "property before any element"));
      PlyProperty property;
      std::string_view typeName = nextToken(rest);
      if (typeName == "list") {
        property.isList = true;
        std::string_view countName = nextToken(rest);
        if (!parseType(countName, property.countType))
          return makeError(at(file, number, "unknown property type " + quoted(countName)));
        typeName = nextToken(rest);
      }
      if (!parseType(typeName, property.type))
        return makeError(at(file, number, "unknown property type " + quoted(typeName)));
      property.name = std::string(nextToken(rest));
      if (property.name.empty()) return makeError(at(file, number, "property without a name"));
      PlyElement& element = header.elements.back();
      if (element.properties.size() == kMaxProperties)
        return makeError(at(file, number,
                            "element " + quoted(element.name) + " has more than " +
                                std::to_string(kMaxProperties) +
                                " properties, the most supported"));
      element.properties.push_back(std::move(property));
    } else if (keyword != "comment" && keyword != "obj_info" && !keyword.empty()) {
      return makeError(at(file, number, "unknown header line " + quoted(keyword)));
    }
  }
  return makeError(file + ": no end_header line");
}

// Values of an ASCII body: one element row per line, blank-separated.
class AsciiSource {
 public:
  AsciiSource(const std::string& file, std::string_view body, std::size_t firstLine)
      : file_(file), cursor_(body), lineOffset_(firstLine) {}

  bool beginRow() {
    std::string_view line;
    while (cursor_.next(line)) {
      rest_ = line;
      std::string_view probe = line;
      if (!nextToken(probe).empty()) return true;
    }
    return false;
  }
  bool read(PlyType /*type*/, double& value, std::string& problem) {
    std::string_view token = nextToken(rest_);
    if (token.empty()) {
      problem = "too few values";
      return false;
    }
    if (!parseDouble(token, value)) {
      problem = "bad number " + quoted(token);
      return false;
    }
    return true;
  }
  bool endRow(std::string& problem) {
    if (nextToken(rest_).empty()) return true;
    problem = "too many values";
    return false;
  }
  std::string where(const std::string& /*element*/, std::size_t /*row*/,
                    const std::string& what) const {
    return at(file_, lineOffset_ + cursor_.lineNumber(), what);
  }

 private:
  const std::string& file_;
  LineCursor cursor_;
  std::size_t lineOffset_;
  std::string_view rest_;
};

// Values of a binary body; binary data has no lines, so messages name the element and row.
class BinarySource {
 public:
  BinarySource(const std::string& file, std::string_view body, bool bigEndian)
      : file_(file), body_(body), swap_(bigEndian != (std::endian::native == std::endian::big)) {}

  bool beginRow() { return true; }
  bool read(PlyType type, double& value, std::string& problem) {
    switch (type) {
      case PlyType::int8:
        return take<std::int8_t, std::uint8_t>(value, problem);
      case PlyType::uint8:
        return take<std::uint8_t, std::uint8_t>(value, problem);
      case PlyType::int16:
        return take<std::int16_t, std::uint16_t>(value, problem);
      case PlyType::uint16:
        return take<std::uint16_t, std::uint16_t>(value, problem);
      case PlyType::int32:
        return take<std::int32_t, std::uint32_t>(value, problem);
      case PlyType::uint32:
        return take<std::uint32_t, std::uint32_t>(value, problem);
      case PlyType::float32:
        return take<float, std::uint32_t>(value, problem);
      case PlyType::float64:
        return take<double, std::uint64_t>(value, problem);
    }
    return false;
  }
  bool endRow(std::string& /*problem*/) { return true; }
  std::string where(const std::string& element, std::size_t row, const std::string& what) const {
    return file_ + ": element " + quoted(element) + " row " + std::to_string(row) + ": " + what;
  }

 private:
  template <class T, class Bits>
  bool take(double& value, std::string& problem) {
    if (body_.size() - pos_ < sizeof(T)) {
      problem = "file ends early";
      return false;
    }
    Bits bits;
    std::memcpy(&bits, body_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    if (swap_) bits = swapBytes(bits);
    value = static_cast<double>(std::bit_cast<T>(bits));
    return true;
  }
  static std::uint8_t swapBytes(std::uint8_t bits) { return bits; }
  static std::uint16_t swapBytes(std::uint16_t bits) { return __builtin_bswap16(bits); }
  static std::uint32_t swapBytes(std::uint32_t bits) { return __builtin_bswap32(bits); }
  static std::uint64_t swapBytes(std::uint64_t bits) { return __builtin_bswap64(bits); }

  const std::string& file_;
  std::string_view body_;
  std::size_t pos_ = 0;
  bool swap_;
};

// A value as a message shows it: integers without a fraction.
std::string formatValue(double value) {
  if (value == std::floor(value) && std::fabs(value) < 1e15)
    return std::to_string(static_cast<long long>(value));
  char text[32];
  auto [end, ec] = std::to_chars(text, text + sizeof text, value);
  return std::string(text, ec == std::errc() ? end : text);
}

bool isIndex(double value, std::size_t limit) {
  return value >= 0 && value == std::floor(value) && value < static_cast<double>(limit);
}

template <class Source>
Result<Mesh> readBody(const PlyHeader& header, Source& source, const std::string& file,
                      std::size_t bodyBytes) {
  const PlyElement* vertexElement = nullptr;
  for (const PlyElement& element : header.elements)
    if (element.name == "vertex") vertexElement = &element;
  if (!vertexElement) return makeError(file + ": no vertex element");
  const std::size_t vertexCount = vertexElement->count;

  // The header's count is only a claim, so memory is reserved for no more vertices than the
  // bytes could hold (three at least) and filled as rows are read.
  std::vector<double> xyz;
  xyz.reserve(3 * std::min(vertexCount, bodyBytes / 3));
  std::vector<std::uint32_t> triangles;
  std::vector<std::uint32_t> polygon;
  std::string problem;
  for (const PlyElement& element : header.elements) {
    const bool isVertex = &element == vertexElement;
    const bool isFace = element.name == "face";
    // Which property feeds which coordinate (-1: none), or which list holds the face indices.
    // readHeader allows no more than kMaxProperties.
    int axisOf[kMaxProperties];
    unsigned axesFound = 0;  // one bit per axis
    for (std::size_t p = 0; p < element.properties.size() && p < kMaxProperties; ++p) {
      const std::string& name = element.properties[p].name;
      axisOf[p] = -1;
      if (isVertex && !element.properties[p].isList && name.size() == 1 && name[0] >= 'x' &&
          name[0] <= 'z') {
        axisOf[p] = name[0] - 'x';
        axesFound |= 1u << axisOf[p];
      }
      if (isFace && element.properties[p].isList &&
          (name == "vertex_indices" || name == "vertex_index")) {
        axisOf[p] = 3;
      }
    }
    if (isVertex && axesFound != 7u) return makeError(file + ": vertex element lacks x, y or z");

    // An element without properties has no data (and a huge count would only spin).
    if (element.properties.empty()) continue;

    for (std::size_t row = 0; row < element.count; ++row) {
      double point[3] = {0, 0, 0};
      if (!source.beginRow())
        return makeError(file + ": file ends inside element " + quoted(element.name));
      for (std::size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty& property = element.properties[p];
        double value = 0;
        if (!property.isList) {
          if (!source.read(property.type, value, problem))
            return makeError(source.where(element.name, row, problem));
          if (axisOf[p] >= 0) {
            if (!std::isfinite(value))
              return makeError(source.where(element.name, row, "non-finite coordinate"));
            point[axisOf[p]] = value;
          }
          continue;
        }
        double count = 0;
        if (!source.read(property.countType, count, problem))
          return makeError(source.where(element.name, row, problem));
        if (!(count >= 0 && count == std::floor(count) && count < 1e9))
          return makeError(source.where(element.name, row, "bad list length"));
        const bool keep = axisOf[p] == 3;
        if (keep && count < 3)
          return makeError(source.where(element.name, row,
                                        "face needs at least 3 vertices, found " +
                                            std::to_string(static_cast<long long>(count))));
        polygon.clear();
        for (std::size_t k = 0; k < static_cast<std::size_t>(count); ++k) {
          if (!source.read(property.type, value, problem))
            return makeError(source.where(element.name, row, problem));
          if (!keep) continue;
          if (!isIndex(value, vertexCount))
            return makeError(source.where(element.name, row,
                                          "vertex index " + formatValue(value) + " out of range (" +
                                              std::to_string(vertexCount) + " vertices)"));
          polygon.push_back(static_cast<std::uint32_t>(value));
        }
        if (keep) appendFan(triangles, polygon.data(), polygon.size());
      }
      if (!source.endRow(problem)) return makeError(source.where(element.name, row, problem));
      if (isVertex) xyz.insert(xyz.end(), point, point + 3);
    }
  }
  return makeMesh(xyz, triangles);
}

}  // namespace

Result<Mesh> readPly(const std::string& file, std::string_view bytes) {
  Result<PlyHeader> header = readHeader(file, bytes);
  if (!header) return header.error();
  std::string_view body = bytes.substr(header->dataOffset);
  if (header->format == PlyFormat::ascii) {
    // Each row of an ASCII body is one line. A count larger than the lines there are is a lie
    // best named as such: read on, the rows of the next element would be taken for its own.
    std::size_t lines = 0;
    LineCursor cursor(body);
    for (std::string_view line; cursor.next(line);) {
      std::string_view probe = line;
      if (!nextToken(probe).empty()) ++lines;
    }
    for (const PlyElement& element : header->elements)
      if (!element.properties.empty() && element.count > lines)
        return makeError(file + ": the header claims " + std::to_string(element.count) + " " +
                         quoted(element.name) + " rows, but the data has only " +
                         std::to_string(lines) + " lines");
    AsciiSource source(file, body, header->lines);
    return readBody(*header, source, file, body.size());
  }
  BinarySource source(file, body, header->format == PlyFormat::binaryBigEndian);
  return readBody(*header, source, file, body.size());
}

}  // namespace arap::detail
