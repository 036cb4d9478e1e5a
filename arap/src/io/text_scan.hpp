#pragma once
// Line and token scanning for the text mesh readers. They scan by hand rather than through
// iostreams because messages need exact line numbers, and numbers go through std::from_chars
// because it rounds correctly: a mesh written with shortest round-trip digits reads back equal.
#include <charconv>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

namespace arap::detail {

/// Walks a text line by line, numbering lines from 1 and dropping a trailing '\r'.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : text_(text) {}

  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const char* start = text_.data() + pos_;
    const void* newline = std::memchr(start, '\n', text_.size() - pos_);
    std::size_t length = newline
                             ? static_cast<std::size_t>(static_cast<const char*>(newline) - start)
                             : text_.size() - pos_;
    pos_ += length + (newline ? 1 : 0);
    if (length > 0 && start[length - 1] == '\r') --length;
    line = std::string_view(start, length);
    ++number_;
    return true;
  }
  std::size_t lineNumber() const { return number_; }
  /// Bytes consumed so far (where binary data starts after a text header).
  std::size_t offset() const { return pos_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t number_ = 0;
};

inline bool isBlank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

/// Splits the next blank-separated token off the front of `rest` (empty at the end).
inline std::string_view nextToken(std::string_view& rest) {
  std::size_t begin = 0;
  while (begin < rest.size() && isBlank(rest[begin])) ++begin;
  std::size_t end = begin;
  while (end < rest.size() && !isBlank(rest[end])) ++end;
  std::string_view token = rest.substr(begin, end - begin);
  rest.remove_prefix(end);
  return token;
}

/// Parses the whole token as a double. "nan", "inf" and overflow parse (as non-finite values):
/// callers decide whether those are allowed.
inline bool parseDouble(std::string_view token, double& value) {
  // from_chars refuses a leading '+', which some writers emit.
  if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, value);
  if (token.empty() || ptr != end) return false;
  if (ec == std::errc::result_out_of_range) {
    // from_chars leaves the value alone on overflow and underflow; strtod gives inf or the
    // nearest tiny value, which is what the number means.
    value = std::strtod(std::string(token).c_str(), nullptr);
    return true;
  }
  return ec == std::errc();
}

/// Parses the whole token as a signed integer.
inline bool parseInteger(std::string_view token, long long& value) {
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, value);
  return ec == std::errc() && ptr == end && !token.empty();
}

/// A token as it appears in a message: quoted, and cut short if very long.
inline std::string quoted(std::string_view token) {
  constexpr std::size_t kMaxShown = 40;
  std::string out(1, '\'');
  out.append(token.substr(0, kMaxShown));
  if (token.size() > kMaxShown) out.append("...");
  out.push_back('\'');
  return out;
}

/// "FILE:LINE: what" for messages that point at a line.
inline std::string at(const std::string& file, std::size_t line, const std::string& what) {
  return file + ":" + std::to_string(line) + ": " + what;
}

}  // namespace arap::detail
