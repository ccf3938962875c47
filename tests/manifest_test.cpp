// SPDX-License-Identifier: Apache-2.0
// Reading manifests and frame records back (jobs/flythrough/manifest.h): the typed getters of
// render/json_reader.h, each error with its JSON path; unknown keys let through (records are
// read back by versions older than their writer).
#include "jobs/flythrough/manifest.h"

#include <gtest/gtest.h>

namespace xmpvo {
namespace {

using nlohmann::json;

Manifest TwoFrames() {
  Manifest m;
  m.job_file = "job.json";
  m.job_hash = "abc";
  m.num_frames = 2;
  m.range = FrameRange{0, 2, 1};
  m.host = "h";
  m.cores = 2;
  m.threads = 2;
  for (uint32_t i = 0; i < 2; ++i) {
    FrameRecord r;
    r.index = i;
    r.file = "frame_000" + std::to_string(i) + ".exr";
    r.ok = true;
    r.method = "xmpvo";
    r.camera.width = 64;
    r.camera.height = 32;
    r.cycles = i;
    if (i == 1) r.audit = FrameAudit{100, 90, 0, 0, 1, 0, 2.5};
    m.frames.push_back(r);
  }
  return m;
}

std::string Refusal(const json& j) {
  const Result<Manifest> m = ManifestFromJson(j, "m.json");
  return m.ok() ? std::string("(accepted)") : m.message();
}

TEST(ManifestJson, RoundTrips) {
  const Result<Manifest> back =
      ManifestFromJson(json::parse(ManifestJson(TwoFrames()).dump()), "m.json");
  ASSERT_TRUE(back.ok()) << back.message();
  ASSERT_EQ(back->frames.size(), 2u);
  EXPECT_EQ(back->frames[1].cycles, 1u);
  EXPECT_EQ(back->frames[1].camera.width, 64u);
  ASSERT_TRUE(back->frames[1].audit.has_value());
  EXPECT_EQ(back->frames[1].audit->ambiguous_rays, 1u);
  EXPECT_FALSE(back->frames[0].audit.has_value());
  ASSERT_TRUE(back->range.has_value());
  EXPECT_EQ(back->range->end, 2u);
}

TEST(ManifestJson, CompositorCountersRoundTripAndReadAsZeroWhenAbsent) {
  FrameRecord r = TwoFrames().frames[0];
  r.terminated_pixels = 11, r.skipped_fragments = 22, r.empty_cells = 33;
  json j = json::parse(FrameRecordJson(r).dump());
  EXPECT_EQ(j["terminated_pixels"], 11);
  const Result<FrameRecord> back = FrameRecordFromJson(j, "side.json");
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back->terminated_pixels, 11u);
  EXPECT_EQ(back->skipped_fragments, 22u);
  EXPECT_EQ(back->empty_cells, 33u);
  // A record written before the counters existed.
  for (const char* k : {"terminated_pixels", "skipped_fragments", "empty_cells"}) j.erase(k);
  const Result<FrameRecord> old = FrameRecordFromJson(j, "side.json");
  ASSERT_TRUE(old.ok()) << old.message();
  EXPECT_EQ(old->terminated_pixels, 0u);
  EXPECT_EQ(old->empty_cells, 0u);
  j["empty_cells"] = "many";
  const Result<FrameRecord> bad = FrameRecordFromJson(j, "side.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("empty_cells"), std::string::npos) << bad.message();
}

TEST(ManifestJson, ErrorsNameTheirJsonPath) {
  const json good = json::parse(ManifestJson(TwoFrames()).dump());
  struct Case {
    const char* what;
    json manifest;
    const char* fragment;
  };
  std::vector<Case> cases;
  auto with = [&](const char* what, auto edit, const char* fragment) {
    json j = good;
    edit(j);
    cases.push_back({what, j, fragment});
  };
  with("negative index", [](json& j) { j["frames"][1]["index"] = -1; },
       "m.json: frames[1].index: -1 is out of range: expected an integer from 0");
  with("fraction", [](json& j) { j["frames"][0]["cycles"] = 1.5; },
       "m.json: frames[0].cycles: expected an integer, got the fraction 1.5");
  with("string for a number", [](json& j) { j["frames"][0]["sort_ms"] = "fast"; },
       "m.json: frames[0].sort_ms: expected a number, got a string");
  with("bad status", [](json& j) { j["frames"][0]["status"] = "done"; },
       "m.json: frames[0].status: \"done\" is not one of \"ok\", \"failed\"");
  with("missing camera member", [](json& j) { j["frames"][1]["camera"].erase("up"); },
       "m.json: frames[1].camera.up: missing");
  with("bad camera size", [](json& j) { j["frames"][1]["camera"]["size"] = {1, 2, 3}; },
       "m.json: frames[1].camera.size: expected [width, height]");
  with("audit member", [](json& j) { j["frames"][1]["audit"]["rays"] = true; },
       "m.json: frames[1].audit.rays: expected an integer, got a boolean");
  with("frames not an array", [](json& j) { j["frames"] = 3; },
       "m.json: frames: expected an array");
  with("not an object", [](json& j) { j = json::array(); },
       "m.json: (top level): expected an object");
  for (const Case& c : cases) {
    const std::string message = Refusal(c.manifest);
    EXPECT_NE(message.find(c.fragment), std::string::npos) << c.what << "\n" << message;
    EXPECT_NE(message.find("not a manifest written by xmpvo run?"), std::string::npos)
        << c.what << "\n" << message;
  }
}

TEST(ManifestJson, SeveralErrorsAreReportedTogether) {
  json j = json::parse(ManifestJson(TwoFrames()).dump());
  j["frames"][0].erase("method");
  j["frames"][1]["render_ms"] = nullptr;
  const std::string message = Refusal(j);
  EXPECT_NE(message.find("frames[0].method: missing"), std::string::npos) << message;
  EXPECT_NE(message.find("frames[1].render_ms: expected a number, got null"), std::string::npos)
      << message;
}

TEST(ManifestJson, KeysOfNewerWritersAreLetThrough) {
  json j = json::parse(ManifestJson(TwoFrames()).dump());
  j["frames"][0]["a_counter_added_later"] = 7;
  j["machine"]["gpu"] = "none";
  const Result<Manifest> m = ManifestFromJson(j, "m.json");
  EXPECT_TRUE(m.ok()) << m.message();

  json record = json::parse(FrameRecordJson(TwoFrames().frames[1]).dump());
  record["another_counter"] = 1;
  const Result<FrameRecord> r = FrameRecordFromJson(record, "side.json");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->index, 1u);
  record.erase("index");
  const Result<FrameRecord> bad = FrameRecordFromJson(record, "side.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("side.json: index: missing"), std::string::npos) << bad.message();
}

}  // namespace
}  // namespace xmpvo
