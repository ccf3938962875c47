// SPDX-License-Identifier: Apache-2.0
// The audit's sampling and modes in jobs (`audit.rays: {"stride": N}`, `audit.mode`,
// `xmpvo run --audit-stride/--audit-mode`, the manifest's record of both), `xmpvo audit
// --audit-stride/--audit-mode`, and `xmpvo bench --frames` with `--baseline` (ourselves):
// its keys, not its timings.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "run_test_util.h"
#include "test_folder.h"
#include "test_paths.h"

namespace xmpvo {
namespace {

using nlohmann::json;
using test::ReadJson;

std::string Folder(const std::string& name) { return test::Folder("audit_sampling/" + name); }

std::string WriteJob(const std::string& dir, const std::string& audit) {
  const std::string path = dir + "/tiny.json";
  std::ofstream(path) << R"({"mesh": "builtin:cheese,cells=2000",
    "camera": {"frames": 2, "orbit": {"elevation": 25}},
    "render": {"size": [37, 22]},
    "sort": {"method": "centroid"},
    "audit": )" << audit
                      << R"(, "output": {"folder": ")" << dir << R"(/out"}})";
  return path;
}

// Runs the tiny job with this audit object and extra options; its manifest (empty on failure).
json RunTinyJob(const std::string& name, const std::string& audit,
                const std::string& options = "") {
  const std::string dir = Folder(name);
  const test::CmdResult r = test::Xmpvo("run " + WriteJob(dir, audit) + " --quiet" + options, true);
  EXPECT_EQ(r.status, 0) << r.out;
  return r.status == 0 ? ReadJson(dir + "/out/manifest.json") : json::object();
}

TEST(AuditSampling, AStrideAuditsOneRayPerBlockAndTheManifestSaysSo) {
  const json m = RunTinyJob("stride", R"({"rays": {"stride": 2}, "fail_on_violation": false})");
  EXPECT_EQ(m["job"]["audit"]["rays"], json({{"stride", 2}}));
  for (const json& f : m["frames"]) {
    EXPECT_EQ(f["audit"]["stride"], 2);
    EXPECT_EQ(f["audit"]["rays"], 19 * 11);  // ceil(37/2) x ceil(22/2)
    EXPECT_EQ(f["audit"]["mode"], "walk");
    EXPECT_TRUE(f["audit"].contains("fallback_rays"));
  }
  // --audit-stride overrides the job; all-hits gives the same verdicts.
  const json m2 = RunTinyJob("stride_cli", R"({"rays": "all", "fail_on_violation": false})",
                             " --audit-stride 3 --audit-mode all-hits");
  EXPECT_EQ(m2["job"]["audit"]["mode"], "all-hits");
  for (const json& f : m2["frames"]) {
    EXPECT_EQ(f["audit"]["stride"], 3);
    EXPECT_EQ(f["audit"]["rays"], 13 * 8);
    EXPECT_EQ(f["audit"]["mode"], "all-hits");
  }
  // The same sampled rays in walk mode: the same verdicts.
  const json m3 =
      RunTinyJob("stride_walk", R"({"rays": {"stride": 3}, "fail_on_violation": false})");
  for (size_t i = 0; i < m3["frames"].size(); ++i)
    for (const char* key :
         {"rays", "rays_hit", "violating_rays", "violating_pairs", "ambiguous_rays"})
      EXPECT_EQ(m3["frames"][i]["audit"][key], m2["frames"][i]["audit"][key]) << key;
}

// A job that does not say samples one ray per 2 x 2 pixels; "pixels" (or "all") asks for
// every pixel; the manifest says which, with the rays per frame; the sampled verdicts are
// the every-pixel audit's at those pixels, so the sampled run finds the violations too.
TEST(AuditSampling, AJobSamplesTwoByTwoByDefaultAndPixelsAuditsEveryPixel) {
  const json m = RunTinyJob("default", R"({"fail_on_violation": false})");
  EXPECT_EQ(m["job"]["audit"]["rays"], json({{"stride", 2}}));
  const json m2 = RunTinyJob("pixels", R"({"rays": "pixels", "fail_on_violation": false})");
  EXPECT_EQ(m2["job"]["audit"]["rays"], "pixels");
  EXPECT_NE(m["job_hash"], m2["job_hash"]);  // they audit different rays
  ASSERT_EQ(m["frames"].size(), m2["frames"].size());
  for (size_t i = 0; i < m["frames"].size(); ++i) {
    const json &a = m["frames"][i]["audit"], &b = m2["frames"][i]["audit"];
    EXPECT_EQ(a["stride"], 2);
    EXPECT_EQ(a["rays"], 19 * 11);
    EXPECT_EQ(b["stride"], 1);
    EXPECT_EQ(b["rays"], 37 * 22);
    EXPECT_LE(a["violating_rays"].get<uint64_t>(), b["violating_rays"].get<uint64_t>());
    EXPECT_GT(b["violating_rays"].get<uint64_t>(), 0u);  // centroid on the cheese
    EXPECT_GT(a["violating_rays"].get<uint64_t>(), 0u);
  }
  // An explicit stride 1 is every pixel too.
  const std::string dir3 = Folder("stride1");
  const std::string job3 = WriteJob(dir3, R"({"rays": {"stride": 1}, "fail_on_violation": false})");
  const test::CmdResult r = test::Xmpvo("run " + job3 + " --quiet --check --json", false);
  ASSERT_EQ(r.status, 0) << r.out;
  const json checked = json::parse(r.out);
  EXPECT_EQ(checked["job"]["audit"]["rays"], "pixels");
  EXPECT_EQ(checked["job_hash"], m2["job_hash"]);
}

TEST(AuditSampling, BadRaysAndModesExit2NamingTheKey) {
  const std::string dir = Folder("bad");
  for (const auto& [audit, words] :
       {std::pair<std::string, std::string>{R"({"rays": {"stride": 0}})", "audit.rays.stride"},
        {R"({"rays": {"strde": 2}})", "strde"},
        {R"({"rays": "some"})", "audit.rays"},
        {R"({"mode": "fast"})", "audit.mode"}}) {
    const std::string job = WriteJob(dir, audit);
    const test::CmdResult r = test::Xmpvo("run " + job + " --check", true);
    EXPECT_EQ(r.status, 2) << audit << ": " << r.out;
    EXPECT_NE(r.out.find(words), std::string::npos) << audit << ": " << r.out;
  }
  const std::string job = WriteJob(dir, R"({"every": 1})");
  EXPECT_EQ(test::Xmpvo("run " + job + " --audit-stride 0 --check", true).status, 2);
  EXPECT_EQ(test::Xmpvo("run " + job + " --audit-mode quick --check", true).status, 2);
}

TEST(AuditSampling, AuditCommandTakesStrideAndMode) {
  const std::string dir = Folder("audit_cmd");
  const std::string order = dir + "/order.txt";
  const std::string view = " --eye 60,50,30 --target 17,17,16 --size 41x23";
  test::CmdResult s =
      test::Xmpvo("sort builtin:cheese,cells=2000 --method centroid" + view + " --out " + order);
  ASSERT_EQ(s.status, 0) << s.out;
  json walk, all;
  for (const char* mode : {"walk", "all-hits"}) {
    const test::CmdResult r =
        test::Xmpvo("audit builtin:cheese,cells=2000 --order " + order + view +
                    " --audit-stride 2 --audit-mode " + mode + " --json");
    ASSERT_TRUE(r.status == 0 || r.status == 3) << r.out;
    (std::string(mode) == "walk" ? walk : all) = json::parse(r.out);
  }
  EXPECT_EQ(walk["rays"], 21 * 12);
  EXPECT_EQ(walk["stride"], 2);
  EXPECT_EQ(walk["mode"], "walk");
  EXPECT_EQ(all["mode"], "all-hits");
  for (const char* key :
       {"rays", "rays_hit", "violating_rays", "violating_pairs", "ambiguous_rays"})
    EXPECT_EQ(walk[key], all[key]) << key;
  EXPECT_EQ(
      test::Xmpvo("audit builtin:cheese,cells=2000 --order " + order + view + " --audit-mode slow")
          .status,
      2);
  EXPECT_EQ(test::Xmpvo("audit builtin:cheese,cells=2000 --order " + order +
                        " --eye 60,50,30 --audit-stride 2")
                .status,
            2);  // sphere rays have no pixels
}

TEST(FrameBench, RunsAJobsFramesAgainstABaselineAndWritesTheKeys) {
  const std::string dir = Folder("bench");
  const std::string job = WriteJob(dir, R"({"every": 1})");
  const std::string out = dir + "/bench.json";
  const test::CmdResult r =
      test::Xmpvo("bench --frames 2 --job " + job + " --baseline " + test::XmpvoBinary() +
                      " --thread-counts '1;2' --repeat 1 --quiet --json-out " + out,
                  true);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("x_audit"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("load average"), std::string::npos) << r.out;
  const json j = ReadJson(out);
  for (const char* key : {"machine", "load_before", "load_after", "job", "mesh", "cells", "size",
                          "baseline", "repeat", "audit_mode", "rows", "summary"})
    EXPECT_TRUE(j.contains(key)) << key;
  ASSERT_EQ(j["rows"].size(), 4u);  // 2 frames x 2 thread counts
  for (const json& row : j["rows"]) {
    for (const char* key : {"frame",
                            "threads",
                            "sort_ms",
                            "render_ms",
                            "audit_ms",
                            "fragments",
                            "ns_per_fragment",
                            "rays",
                            "ns_per_ray",
                            "terminated_pixels",
                            "skipped_fragments",
                            "empty_cells",
                            "violating_rays",
                            "ambiguous_rays",
                            "fallback_rays",
                            "audit_all_hits_ms",
                            "x_walk",
                            "modes_agree",
                            "base_sort_ms",
                            "base_render_ms",
                            "base_audit_ms",
                            "base_fragments",
                            "base_violating_rays",
                            "base_ambiguous_rays",
                            "x_sort",
                            "x_render",
                            "x_audit",
                            "same_verdicts"})
      EXPECT_TRUE(row.contains(key)) << key;
    EXPECT_EQ(row["rays"], 37 * 22);
    EXPECT_TRUE(row["modes_agree"].get<bool>());
    // The baseline is this very binary: the same frames give the same counts.
    EXPECT_TRUE(row["same_verdicts"].get<bool>());
    EXPECT_EQ(row["fragments"], row["base_fragments"]);
  }
  ASSERT_EQ(j["summary"].size(), 2u);
  EXPECT_TRUE(j["summary"][0].contains("median_x_audit"));
}

TEST(FrameBench, BadOptionsExit2) {
  const std::string dir = Folder("bench_bad");
  const std::string job = WriteJob(dir, R"({"every": 1})");
  EXPECT_EQ(test::Xmpvo("bench --frames 0 --job " + job).status, 2);
  EXPECT_EQ(test::Xmpvo("bench --frames 1 --job " + dir + "/missing.json").status, 2);
  EXPECT_EQ(test::Xmpvo("bench --frames 1 --job " + job + " --baseline " + dir + "/nothing").status,
            2);
  EXPECT_EQ(test::Xmpvo("bench --baseline " + test::XmpvoBinary()).status, 2);  // needs --frames
  EXPECT_EQ(test::Xmpvo("bench --frames 1 --job " + job + " --meshes builtin:box").status, 2);
}

}  // namespace
}  // namespace xmpvo
