// SPDX-License-Identifier: Apache-2.0
// Test files on disk: every test of this process writes under one folder (CTest runs tests
// in parallel, and other build folders run the suites too), removed at the end when every
// test passed, kept for a look otherwise.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

#include <gtest/gtest.h>

namespace xmpvo::test {

inline std::filesystem::path ProcessRoot() {
  return std::filesystem::path(testing::TempDir()) / ("xmpvo_tests_" + std::to_string(getpid()));
}

class RemoveProcessRootWhenPassed : public testing::Environment {
 public:
  void TearDown() override {
    if (testing::UnitTest::GetInstance()->Passed()) {
      std::error_code ec;
      std::filesystem::remove_all(ProcessRoot(), ec);
    }
  }
};
// Registered once per process, before RUN_ALL_TESTS (an inline variable's initialiser).
inline const testing::Environment* const kRemoveProcessRoot =
    testing::AddGlobalTestEnvironment(new RemoveProcessRootWhenPassed);

// An empty folder ProcessRoot()/name (emptied if an earlier test left it).
inline std::string Folder(const std::string& name) {
  const std::filesystem::path p = ProcessRoot() / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

}  // namespace xmpvo::test
