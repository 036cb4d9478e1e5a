#pragma once
// Numbers as the writers print them: doubles in the shortest digits that read back to the same
// double (std::to_chars), so that a write-read round trip is exact.
#include <charconv>
#include <cstdint>
#include <string>

namespace arap::detail {

inline void appendNumber(std::string& out, double value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, value);
  out.append(text, result.ptr);
}

inline void appendNumber(std::string& out, std::uint64_t value) {
  char text[24];
  const auto result = std::to_chars(text, text + sizeof text, value);
  out.append(text, result.ptr);
}

}  // namespace arap::detail
