// SPDX-License-Identifier: Apache-2.0
// WorkerThreads: joins oneTBB's worker threads when it goes out of scope. A program that
// calls xmpvo (the CLI, the tests, a library user) makes one at the top of main(), around
// every xmpvo call. Without it the workers may still be running, and exiting, while static
// destructors run and, in a -DXMPVO_SANITIZE build, while LeakSanitizer stops every thread
// to scan memory at exit: its tracer then crashed now and then after a clean run.
#pragma once

#include <new>

#include <tbb/global_control.h>

namespace xmpvo {

class WorkerThreads {
 public:
  WorkerThreads() : handle_(tbb::attach{}) {}
  ~WorkerThreads() { Join(); }

  // Waits for the workers to finish; true when they did (or Join already ran). finalize()
  // fails only while another handle or a task_arena is still alive, or inside a task; the
  // workers are then left to oneTBB as without this object, so that is not an error.
  bool Join() {
    if (!handle_) return joined_;
    joined_ = tbb::finalize(handle_, std::nothrow);
    return joined_;
  }

  WorkerThreads(const WorkerThreads&) = delete;
  WorkerThreads& operator=(const WorkerThreads&) = delete;

 private:
  tbb::task_scheduler_handle handle_;
  bool joined_ = false;
};

}  // namespace xmpvo
