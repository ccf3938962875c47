// SPDX-License-Identifier: Apache-2.0
// ParseError: thrown inside a reader with a message that already names the file and the
// line or byte offset; each reader's entry point catches it once and returns a Status.
#pragma once

#include <new>
#include <stdexcept>
#include <string>

#include "engine/util/status.h"

namespace xmpvo {

class ParseError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The catch-once boundary of every reader: runs `read()` and turns a ParseError, or an
// allocation a corrupt count made fail, into a Status naming `name`.
template <class Read>
auto CatchParseErrors(const std::string& name, Read&& read) -> decltype(read()) {
  try {
    return read();
  } catch (const ParseError& e) {
    return Status::Error(e.what());
  } catch (const std::bad_alloc&) {
    return Status::Error(name +
                         ": out of memory while reading (are the counts in the file right?)");
  } catch (const std::length_error&) {
    return Status::Error(name + ": a count in the file is too large");
  }
}

}  // namespace xmpvo
