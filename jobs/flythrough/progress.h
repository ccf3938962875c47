// SPDX-License-Identifier: Apache-2.0
// Progress of a long run and its cancellation (pbrt's ProgressReporter, Geogram's
// ProgressTask): atomic counters updated by the frames as they finish, shown as a bar
// redrawn in place on a terminal (isatty) or as one plain line per frame otherwise (logs),
// and a Ctrl-C handler that only sets a flag, so the pipeline stops taking new frames, lets
// the frames in flight finish and still writes a valid manifest.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>

#include "engine/util/timer.h"

namespace xmpvo {

// While alive, SIGINT and SIGTERM set a flag instead of killing the process; a second
// signal kills it as usual (the default action is restored by the first). One at a time.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
  static bool Requested();
};

class Progress {
 public:
  // `total`: frames this run renders; `out`: where to print (stderr); `tty`: draw a bar.
  Progress(uint32_t total, FILE* out, bool tty, bool quiet);
  // Thread-safe. `line` is the plain-log description of the frame.
  void FrameFinished(bool ok, uint64_t violating_rays, const std::string& line);
  void Finish();

 private:
  double elapsed_s() const { return timer_.ms() / 1000.0; }
  void DrawLocked();  // with mutex_ held

  const uint32_t total_;
  FILE* out_;
  const bool tty_, quiet_;
  std::atomic<uint32_t> done_{0}, failed_{0};
  std::atomic<uint64_t> violating_rays_{0};
  std::mutex mutex_;  // one writer of the terminal at a time
  Timer timer_;
  bool bar_drawn_ = false;
};

// "1 min 05 s", "12.3 s".
std::string FormatSeconds(double s);

}  // namespace xmpvo
