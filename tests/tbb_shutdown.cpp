// SPDX-License-Identifier: Apache-2.0
// Joins oneTBB's worker threads after the last test of a xmpvo_tests process, as the
// xmpvo binary's main() does (engine/util/worker_threads.h).
#include <cstdio>
#include <optional>

#include <gtest/gtest.h>

#include "engine/util/worker_threads.h"

namespace {

class TbbShutdown : public ::testing::Environment {
 public:
  void SetUp() override { workers_.emplace(); }
  // Says so when the workers could not be joined: then LeakSanitizer may meet them still
  // running at exit (its tracer crashed once at the exit of a passed test).
  void TearDown() override {
    if (!workers_->Join())
      std::fprintf(stderr, "[ warn ] oneTBB's worker threads were not joined at exit\n");
    workers_.reset();
  }

 private:
  std::optional<xmpvo::WorkerThreads> workers_;
};

// gtest_main runs the registered environments around all tests.
[[maybe_unused]] ::testing::Environment* const kTbbShutdown =
    ::testing::AddGlobalTestEnvironment(new TbbShutdown);

}  // namespace
