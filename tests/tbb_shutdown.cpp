// SPDX-License-Identifier: Apache-2.0
// Joins oneTBB's worker threads after the last test of a xmpvo_tests process, as the
// xmpvo binary's main() does (engine/util/worker_threads.h).
#include <optional>

#include <gtest/gtest.h>

#include "engine/util/worker_threads.h"

namespace {

class TbbShutdown : public ::testing::Environment {
 public:
  void SetUp() override { workers_.emplace(); }
  void TearDown() override { workers_.reset(); }

 private:
  std::optional<xmpvo::WorkerThreads> workers_;
};

// gtest_main runs the registered environments around all tests.
[[maybe_unused]] ::testing::Environment* const kTbbShutdown =
    ::testing::AddGlobalTestEnvironment(new TbbShutdown);

}  // namespace
