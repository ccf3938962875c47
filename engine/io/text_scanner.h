// SPDX-License-Identifier: Apache-2.0
// TextScanner: whitespace-separated tokens of an ASCII mesh file with line tracking, so
// every error says "FILE:LINE: what". All failures throw ParseError.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace xmpvo {

class TextScanner {
 public:
  // `text` must outlive the scanner. `first_line` numbers the first line of `text`, and
  // `base_offset` its byte offset in the file, so a scanner can start mid-file.
  TextScanner(std::string_view text, std::string file, int64_t first_line = 1,
              size_t base_offset = 0);

  // Skips whitespace (newlines included); true when nothing but whitespace is left.
  bool AtEnd();
  // Next token; fails with "expected WHAT, found end of file" at the end.
  std::string_view Token(const char* what);
  // Next token without consuming it; empty at the end.
  std::string_view PeekToken();
  int64_t Int(const char* what);
  uint64_t Unsigned(const char* what);
  double Double(const char* what);
  // A double that must be finite (coordinates): NaN or inf fails with the line.
  double FiniteDouble(const char* what);
  // The rest of the current line (without the newline), consumed with it.
  std::string_view RestOfLine();
  // Skips the rest of the current line, including its newline.
  void SkipLine();
  // Fails unless the next token equals `word` (case-insensitive).
  void Expect(std::string_view word);

  int64_t line() const { return line_; }
  size_t offset() const { return base_offset_ + pos_; }  // byte offset in the file
  size_t pos() const { return pos_; }                    // offset within `text`
  const std::string& file() const { return file_; }
  [[noreturn]] void Fail(const std::string& what) const;

 private:
  void SkipSpace();
  std::string_view text_;
  std::string file_;
  size_t pos_ = 0;
  int64_t line_ = 1;
  size_t base_offset_ = 0;
};

// The first token of a file's first bytes `head`, after whitespace and, with
// `hash_comments`, '#' comment lines; empty when `head` holds none. For the readers'
// checks of a file's start before it is read whole.
std::string_view FirstHeadToken(std::string_view head, bool hash_comments);
// True when `token` starts like a number ([+-]digit or digit).
bool LooksNumeric(std::string_view token);

// A token as it may be quoted in a message: at most 40 characters, non-printable as '?'.
std::string Printable(std::string_view token);
// Case-insensitive ASCII comparison, for keywords.
bool EqualsNoCase(std::string_view a, std::string_view b);
// Parses a whole token as a number; false if it is not one (no partial parses).
bool ParseInt(std::string_view token, int64_t& out);
bool ParseDouble(std::string_view token, double& out);

}  // namespace xmpvo
