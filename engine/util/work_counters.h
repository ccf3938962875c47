// SPDX-License-Identifier: Apache-2.0
// Counters that follow one piece of work (one sort) across the threads that run it, so
// that concurrent sorts never mix their numbers. The thread that starts the work installs
// its counters (ScopedWorkCounters); the parallel loops of engine/util/parallel.h install
// the submitting thread's counters in every chunk they run, on whichever thread.
#pragma once

#include <atomic>
#include <cstdint>

namespace xmpvo {

struct WorkCounters {
  std::atomic<uint64_t> exact_fallbacks{0};  // predicate calls the filter could not decide
};

// The counters of the work this thread runs for now; nullptr outside any.
inline WorkCounters*& CurrentWorkCounters() {
  thread_local WorkCounters* current = nullptr;
  return current;
}

// Installs `counters` (may be nullptr) for the current scope and restores the previous
// ones on exit; nests, so a chunk stolen by a waiting thread counts for its own work.
class ScopedWorkCounters {
 public:
  explicit ScopedWorkCounters(WorkCounters* counters) : previous_(CurrentWorkCounters()) {
    CurrentWorkCounters() = counters;
  }
  ~ScopedWorkCounters() { CurrentWorkCounters() = previous_; }
  ScopedWorkCounters(const ScopedWorkCounters&) = delete;
  ScopedWorkCounters& operator=(const ScopedWorkCounters&) = delete;

 private:
  WorkCounters* previous_;
};

}  // namespace xmpvo
