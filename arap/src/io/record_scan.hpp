#pragma once
// Records and tokens for the volume formats (Medit, TetGen, Gmsh): a record is a line that is
// not blank once its comment is cut off; a token stream runs across records. Line numbers are
// the file's, for messages.
#include <cstddef>
#include <string>
#include <string_view>

#include "text_scan.hpp"

namespace arap::detail {

class RecordCursor {
 public:
  /// `comment`: the character that starts a comment running to the end of the line, or '\0'.
  RecordCursor(std::string_view text, char comment) : cursor_(text), comment_(comment) {}

  /// The next record, whole (what is left of the current one is dropped).
  bool nextRecord(std::string_view& record) {
    rest_ = {};  // before `record` is set: nextToken passes rest_ itself
    std::string_view line;
    while (cursor_.next(line)) {
      if (comment_ != '\0') line = line.substr(0, line.find(comment_));
      std::string_view probe = line;
      if (!detail::nextToken(probe).empty()) {
        record = line;
        return true;
      }
    }
    return false;
  }

  /// The next token, on this record or a later one.
  bool nextToken(std::string_view& token) {
    for (;;) {
      token = detail::nextToken(rest_);
      if (!token.empty()) return true;
      if (!nextRecord(rest_)) return false;
    }
  }

  std::size_t lineNumber() const { return cursor_.lineNumber(); }

 private:
  LineCursor cursor_;
  char comment_;
  std::string_view rest_;
};

/// "what" as a message pointing at the current line of `file`.
inline std::string at(const std::string& file, const RecordCursor& cursor,
                      const std::string& what) {
  return at(file, cursor.lineNumber(), what);
}

}  // namespace arap::detail
