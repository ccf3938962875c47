// SPDX-License-Identifier: Apache-2.0
#include "engine/io/text_scanner.h"

#include <charconv>
#include <cmath>
#include <string>

#include "engine/io/parse_error.h"

namespace xmpvo {

namespace {
bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

}  // namespace

std::string_view FirstHeadToken(std::string_view head, bool hash_comments) {
  size_t i = 0;
  while (i < head.size()) {
    const char c = head[i];
    if (IsSpace(c)) {
      ++i;
    } else if (hash_comments && c == '#') {
      const size_t end = head.find('\n', i);
      i = end == std::string_view::npos ? head.size() : end + 1;
    } else {
      size_t j = i;
      while (j < head.size() && !IsSpace(head[j])) ++j;
      return head.substr(i, j - i);
    }
  }
  return {};
}

bool LooksNumeric(std::string_view t) {
  if (!t.empty() && (t[0] == '+' || t[0] == '-')) t.remove_prefix(1);
  return !t.empty() && t[0] >= '0' && t[0] <= '9';
}

std::string Printable(std::string_view token) {
  std::string out;
  for (char c : token.substr(0, 40)) out += (c >= 32 && c < 127) ? c : '?';
  if (token.size() > 40) out += "...";
  return out;
}

bool EqualsNoCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

bool ParseInt(std::string_view token, int64_t& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), out);
  return ec == std::errc() && ptr == token.data() + token.size() && !token.empty();
}

bool ParseDouble(std::string_view token, double& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), out);
  if (ec == std::errc::result_out_of_range) {
    // Denormal underflow is harmless; overflow is reported as non-finite by callers.
    out = std::strtod(std::string(token).c_str(), nullptr);
    return true;
  }
  if (ec == std::errc() && ptr == token.data() + token.size()) return true;
  // Fortran-style exponents (1.0D+03) appear in old UCD files.
  std::string t(token);
  for (char& c : t)
    if (c == 'd' || c == 'D') c = 'e';
  if (t == token) return false;
  auto [p2, e2] = std::from_chars(t.data(), t.data() + t.size(), out);
  return e2 == std::errc() && p2 == t.data() + t.size();
}

TextScanner::TextScanner(std::string_view text, std::string file, int64_t first_line,
                         size_t base_offset)
    : text_(text), file_(std::move(file)), line_(first_line), base_offset_(base_offset) {}

void TextScanner::Fail(const std::string& what) const {
  throw ParseError(file_ + ":" + std::to_string(line_) + ": " + what);
}

void TextScanner::SkipSpace() {
  while (pos_ < text_.size() && IsSpace(text_[pos_])) {
    if (text_[pos_] == '\n') ++line_;
    ++pos_;
  }
}

bool TextScanner::AtEnd() {
  SkipSpace();
  return pos_ >= text_.size();
}

std::string_view TextScanner::Token(const char* what) {
  SkipSpace();
  if (pos_ >= text_.size())
    Fail(std::string("expected ") + what + ", found end of file (truncated file?)");
  size_t start = pos_;
  while (pos_ < text_.size() && !IsSpace(text_[pos_])) ++pos_;
  return text_.substr(start, pos_ - start);
}

std::string_view TextScanner::PeekToken() {
  SkipSpace();
  size_t end = pos_;
  while (end < text_.size() && !IsSpace(text_[end])) ++end;
  return text_.substr(pos_, end - pos_);
}

int64_t TextScanner::Int(const char* what) {
  std::string_view t = Token(what);
  int64_t v = 0;
  if (!ParseInt(t, v))
    Fail(std::string("expected ") + what + " (an integer), found '" + Printable(t) + "'");
  return v;
}

uint64_t TextScanner::Unsigned(const char* what) {
  std::string_view t = Token(what);
  int64_t v = 0;
  if (!ParseInt(t, v) || v < 0)
    Fail(std::string("expected ") + what + " (a non-negative integer), found '" + Printable(t) +
         "'");
  return static_cast<uint64_t>(v);
}

double TextScanner::Double(const char* what) {
  std::string_view t = Token(what);
  double v = 0;
  if (!ParseDouble(t, v))
    Fail(std::string("expected ") + what + " (a number), found '" + Printable(t) + "'");
  return v;
}

double TextScanner::FiniteDouble(const char* what) {
  double v = Double(what);
  if (!std::isfinite(v))
    Fail(std::string(what) + " is not finite (NaN or infinity); fix or remove the vertex");
  return v;
}

std::string_view TextScanner::RestOfLine() {
  size_t start = pos_;
  while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  std::string_view out = text_.substr(start, pos_ - start);
  if (!out.empty() && out.back() == '\r') out.remove_suffix(1);
  if (pos_ < text_.size()) {
    ++pos_;
    ++line_;
  }
  return out;
}

void TextScanner::SkipLine() { (void)RestOfLine(); }

void TextScanner::Expect(std::string_view word) {
  std::string_view t = Token(std::string(word).c_str());
  if (!EqualsNoCase(t, word))
    Fail("expected '" + std::string(word) + "', found '" + Printable(t) + "'");
}

}  // namespace xmpvo
