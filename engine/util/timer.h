// SPDX-License-Identifier: Apache-2.0
// Wall-clock stopwatch in milliseconds.
#pragma once

#include <chrono>

namespace xmpvo {

class Timer {
 public:
  Timer() : start_(std::chrono::steady_clock::now()) {}
  double ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_)
        .count();
  }
  void Reset() { start_ = std::chrono::steady_clock::now(); }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace xmpvo
