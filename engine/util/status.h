// SPDX-License-Identifier: Apache-2.0
// Status and Result: how fallible operations at IO boundaries report failure.
// A failed Status carries one human-readable message that names the file, the line or
// byte offset, what is wrong and, where possible, the fix.
#pragma once

#include <optional>
#include <string>
#include <utility>

#include "engine/util/check.h"

namespace xmpvo {

class [[nodiscard]] Status {
 public:
  Status() = default;  // success
  static Status Ok() { return Status(); }
  static Status Error(std::string message) {
    Status s;
    s.failed_ = true;
    s.message_ = std::move(message);
    return s;
  }
  bool ok() const { return !failed_; }
  const std::string& message() const { return message_; }

 private:
  bool failed_ = false;
  std::string message_;
};

// A value or the Status saying why there is none.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}       // NOLINT: implicit by design
  Result(Status error) : status_(std::move(error)) {  // NOLINT
    XMPVO_CHECK(!status_.ok());
  }
  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  const std::string& message() const { return status_.message(); }
  T& value() & {
    XMPVO_CHECK(ok());
    return *value_;
  }
  const T& value() const& {
    XMPVO_CHECK(ok());
    return *value_;
  }
  T&& value() && {
    XMPVO_CHECK(ok());
    return std::move(*value_);
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace xmpvo
