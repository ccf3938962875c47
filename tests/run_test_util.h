// SPDX-License-Identifier: Apache-2.0
// What the tests of `xmpvo run` share: reading manifests and comparing frames of two runs.
#pragma once

#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "render/image_io.h"

namespace xmpvo::test {

inline nlohmann::json ReadJson(const std::string& path) {
  std::ifstream f(path);
  EXPECT_TRUE(f.good()) << path;
  return nlohmann::json::parse(f);
}

// The frame records without what differs between runs (timings, resumed, the rank).
inline nlohmann::json Comparable(nlohmann::json frames) {
  for (nlohmann::json& f : frames) {
    for (const char* k : {"sort_ms", "render_ms", "write_ms", "resumed", "rank"}) f.erase(k);
    if (f["audit"].is_object()) f["audit"].erase("audit_ms");
  }
  return frames;
}

inline void ExpectSamePixels(const std::string& a, const std::string& b) {
  Result<ImageFile> x = ReadImage(a), y = ReadImage(b);
  ASSERT_TRUE(x.ok()) << x.message();
  ASSERT_TRUE(y.ok()) << y.message();
  ASSERT_EQ(x->image.width, y->image.width);
  ASSERT_EQ(x->image.height, y->image.height);
  EXPECT_TRUE(x->image.rgba == y->image.rgba) << a << " and " << b << " differ";
}

}  // namespace xmpvo::test
