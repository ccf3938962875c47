// SPDX-License-Identifier: Apache-2.0
#include "engine/io/json_limits.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "engine/io/text_scanner.h"

namespace xmpvo {

namespace {

std::string Position(const std::string& source, std::string_view text, size_t at) {
  size_t line = 1, col = 1;
  for (size_t i = 0; i < at && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return source + ":" + std::to_string(line) + ":" + std::to_string(col);
}

bool NumberChar(char c) {
  return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E';
}

}  // namespace

Status CheckJsonLimits(std::string_view text, const std::string& source) {
  int depth = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '"') {  // skip the string, escapes included
      for (++i; i < text.size() && text[i] != '"'; ++i)
        if (text[i] == '\\') ++i;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth)
        return Status::Error(Position(source, text, i) + ": JSON nested deeper than " +
                             std::to_string(kMaxJsonDepth) +
                             " levels of arrays and objects; flatten the document");
    } else if (c == ']' || c == '}') {
      --depth;
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      size_t end = i;
      while (end < text.size() && NumberChar(text[end])) ++end;
      const std::string token(text.substr(i, end - i));
      errno = 0;
      const double x = std::strtod(token.c_str(), nullptr);
      if (std::isinf(x))
        return Status::Error(Position(source, text, i) + ": the number " +
                             Printable(token) +
                             " is beyond the range of a double (about 1.8e308); write a "
                             "smaller value");
      i = end - 1;
    }
  }
  return Status::Ok();
}

}  // namespace xmpvo
