// SPDX-License-Identifier: Apache-2.0
// Joins oneTBB's worker threads after the last test of a xmpvo_tests process, as the
// xmpvo binary's main() does: otherwise workers may still be exiting while LeakSanitizer
// scans memory at exit in a -DXMPVO_SANITIZE build.
#include <new>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

namespace {

class TbbShutdown : public ::testing::Environment {
 public:
  void SetUp() override { workers_ = tbb::task_scheduler_handle{tbb::attach{}}; }
  // Fails (and is ignored) only while a test left an arena or handle alive.
  void TearDown() override { tbb::finalize(workers_, std::nothrow); }

 private:
  tbb::task_scheduler_handle workers_;
};

// gtest_main runs the registered environments around all tests.
[[maybe_unused]] ::testing::Environment* const kTbbShutdown =
    ::testing::AddGlobalTestEnvironment(new TbbShutdown);

}  // namespace
