// ParseError: thrown inside a reader with a message that already names the file and the
// line or byte offset; each reader's entry point catches it once and returns a Status.
#pragma once

#include <stdexcept>
#include <string>

namespace xmpvo {

class ParseError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace xmpvo
