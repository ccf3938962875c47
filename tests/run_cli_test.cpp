// SPDX-License-Identifier: Apache-2.0
// `xmpvo run` end to end on a tiny job: frames and manifest agree, images do not depend on
// the thread count, a killed run resumes without re-rendering finished frames, Ctrl-C
// leaves a valid manifest, --frames parts merged equal one run, a failing frame is
// recorded, audit violations give exit status 3.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "render/image_io.h"
#include "run_test_util.h"
#include "test_folder.h"
#include "test_paths.h"

namespace xmpvo {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::Comparable;
using test::ExpectSamePixels;
using test::ReadJson;

constexpr int kFrames = 6;

// Each suite's folders under the process's test folder (test_folder.h).
std::string Folder(const std::string& name) { return test::Folder("run_cli/" + name); }

// The tiny job: a cheese orbit, every frame audited.
std::string WriteJob(const std::string& dir, const std::string& extra = "") {
  const std::string path = dir + "/tiny.json";
  std::ofstream(path) << R"({"mesh": "builtin:cheese,cells=3000",
    "camera": {"frames": )"
                      << kFrames << R"(, "orbit": {"elevation": 25}},
    "render": {"size": [64, 48], "pixel_type": "float"})"
                      << extra << "}";
  return path;
}

// Runs xmpvo with `env` in front (e.g. "XMPVO_TEST_STOP_AFTER=kill:2"); stderr merged.
test::CmdResult RunXmpvo(const std::string& args, const std::string& env = "") {
  return test::Xmpvo(args, true, env);
}

std::string Meta(const ImageFile& f, const std::string& key) {
  for (const auto& [k, v] : f.metadata)
    if (k == key) return v;
  return "";
}

int64_t MTimeNs(const std::string& path) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return -1;
  return int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
}

// One reference run shared by the tests below (2 threads).
class RunCli : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(Folder("reference"));
    job_ = new std::string(WriteJob(*dir_));
    result_ =
        new test::CmdResult(RunXmpvo("run " + *job_ + " --out " + *dir_ + "/out --threads 2"));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete job_;
    delete result_;
  }
  static std::string Out() { return *dir_ + "/out"; }
  static std::string Frame(const std::string& folder, int i) {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%04d.exr", i);
    return folder + name;
  }
  static std::string* dir_;
  static std::string* job_;
  static test::CmdResult* result_;
};
std::string* RunCli::dir_ = nullptr;
std::string* RunCli::job_ = nullptr;
test::CmdResult* RunCli::result_ = nullptr;

TEST_F(RunCli, FramesAndManifestExistAndAgree) {
  ASSERT_EQ(result_->status, 0) << result_->out;
  const json m = ReadJson(Out() + "/manifest.json");
  EXPECT_EQ(m["num_frames"], kFrames);
  EXPECT_TRUE(m["complete"].get<bool>());
  EXPECT_FALSE(m["interrupted"].get<bool>());
  EXPECT_EQ(m["machine"]["threads"], 2);
  EXPECT_GT(m["machine"]["cores"].get<int>(), 0);
  EXPECT_EQ(m["totals"]["ok"], kFrames);
  EXPECT_EQ(m["totals"]["audited"], kFrames);
  EXPECT_EQ(m["totals"]["violating_rays"], 0);
  EXPECT_GT(m["totals"]["frames_per_second"].get<double>(), 0);
  // The job as resolved: every default is there.
  EXPECT_EQ(m["job"]["sort"]["method"], "xmpvo");
  EXPECT_EQ(m["job"]["render"]["size"], json::array({64, 48}));
  EXPECT_TRUE(m["job"]["camera"]["orbit"].contains("radius"));
  const std::string hash = m["job_hash"];
  EXPECT_EQ(hash.size(), 16u);

  ASSERT_EQ(m["frames"].size(), size_t(kFrames));
  size_t files = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(Out())) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == "manifest.json" || e.path().extension() == ".exr") << name;
    files += e.path().extension() == ".exr";
  }
  EXPECT_EQ(files, size_t(kFrames));  // and no temporary files left
  for (int i = 0; i < kFrames; ++i) {
    const json& f = m["frames"][i];
    EXPECT_EQ(f["index"], i);
    EXPECT_EQ(f["status"], "ok");
    EXPECT_EQ(f["method"], "xmpvo");
    EXPECT_FALSE(f["resumed"].get<bool>());
    for (const char* k : {"sort_ms", "render_ms", "mpvo_arcs", "boundary_arcs", "cycles"})
      EXPECT_TRUE(f.contains(k)) << k;
    EXPECT_GT(f["mpvo_arcs"].get<uint64_t>(), 0u);
    EXPECT_EQ(f["cycles"], 0);
    ASSERT_TRUE(f["audit"].is_object());
    EXPECT_EQ(f["audit"]["violating_rays"], 0);
    EXPECT_GT(f["audit"]["rays_hit"].get<uint64_t>(), 0u);
    EXPECT_TRUE(f["audit"].contains("ambiguous_rays"));
    EXPECT_TRUE(f["audit"]["fallback_rays"].is_number_unsigned());
    // The compositor's savings are in the record, and a terminated pixel is a covered one.
    for (const char* k : {"terminated_pixels", "skipped_fragments", "empty_cells"})
      EXPECT_TRUE(f[k].is_number_unsigned()) << k;
    EXPECT_LE(f["terminated_pixels"].get<uint64_t>(), f["covered_pixels"].get<uint64_t>());
    EXPECT_EQ(f["file"], fs::path(Frame(Out(), i)).filename().string());
    // The EXR says which job and frame it is, and carries the same record.
    Result<ImageFile> exr = ReadImage(Frame(Out(), i));
    ASSERT_TRUE(exr.ok()) << exr.message();
    EXPECT_EQ(exr->image.width, 64u);
    EXPECT_EQ(exr->image.height, 48u);
    EXPECT_EQ(Meta(exr.value(), "xmpvo:job_hash"), hash);
    EXPECT_EQ(Meta(exr.value(), "xmpvo:frame"), std::to_string(i));
    EXPECT_EQ(json::parse(Meta(exr.value(), "xmpvo:camera")), f["camera"]);
    EXPECT_EQ(json::parse(Meta(exr.value(), "xmpvo:record"))["boundary_arcs"], f["boundary_arcs"]);
    EXPECT_EQ(json::parse(Meta(exr.value(), "xmpvo:record"))["skipped_fragments"],
              f["skipped_fragments"]);
    // Something is drawn: the orbit sees the whole cheese.
    double alpha = 0;
    for (size_t p = 3; p < exr->image.rgba.size(); p += 4) alpha += exr->image.rgba[p];
    EXPECT_GT(alpha, 10.0) << i;
  }
  // Consecutive orbit frames are different views.
  EXPECT_NE(m["frames"][0]["camera"]["eye"], m["frames"][1]["camera"]["eye"]);
}

TEST_F(RunCli, ImagesDoNotDependOnTheThreadCount) {
  ASSERT_EQ(result_->status, 0) << result_->out;
  const std::string one = Folder("one_thread");
  const test::CmdResult r = RunXmpvo("run " + *job_ + " --out " + one + " --threads 1");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(ReadJson(one + "/manifest.json")["machine"]["threads"], 1);
  for (int i = 0; i < kFrames; ++i) ExpectSamePixels(Frame(Out(), i), Frame(one, i));
  EXPECT_EQ(Comparable(ReadJson(one + "/manifest.json")["frames"]),
            Comparable(ReadJson(Out() + "/manifest.json")["frames"]));
}

TEST_F(RunCli, AKilledRunResumesWithoutRerenderingFinishedFrames) {
  ASSERT_EQ(result_->status, 0) << result_->out;
  const std::string out = Folder("killed");
  const std::string args = "run " + *job_ + " --out " + out + " --threads 1";
  // SIGKILL right after the second frame is written: no manifest, no cleanup.
  const test::CmdResult killed = RunXmpvo(args, "XMPVO_TEST_STOP_AFTER=kill:2");
  // Died of the signal: the shell that popen runs reports 128 + 9.
  EXPECT_TRUE(killed.status == -1 || killed.status == 137) << killed.status << killed.out;
  EXPECT_FALSE(fs::exists(out + "/manifest.json"));
  std::map<int, int64_t> finished;
  for (int i = 0; i < kFrames; ++i)
    if (fs::exists(Frame(out, i))) finished[i] = MTimeNs(Frame(out, i));
  ASSERT_GE(finished.size(), 2u);
  ASSERT_LT(finished.size(), size_t(kFrames));
  // What a kill during a write leaves: a temporary file beside a missing frame, and a
  // frame file truncated by some other accident (a full disk while copying, say).
  int missing = -1;
  for (int i = kFrames - 1; i >= 0; --i)
    if (!finished.count(i)) missing = i;
  std::ofstream(Frame(out, missing) + ".tmp.99999.0") << "half a frame";
  const int truncated = finished.begin()->first;
  fs::resize_file(Frame(out, truncated), 100);
  finished.erase(truncated);

  const test::CmdResult resumed = RunXmpvo(args + " --resume");
  ASSERT_EQ(resumed.status, 0) << resumed.out;
  EXPECT_NE(resumed.out.find("unreadable"), std::string::npos) << resumed.out;
  const json m = ReadJson(out + "/manifest.json");
  EXPECT_TRUE(m["complete"].get<bool>());
  EXPECT_EQ(m["totals"]["resumed"], finished.size());
  EXPECT_EQ(m["totals"]["rendered"], kFrames - finished.size());
  for (int i = 0; i < kFrames; ++i) {
    EXPECT_EQ(m["frames"][i]["resumed"].get<bool>(), finished.count(i) > 0) << i;
    if (finished.count(i)) {
      EXPECT_EQ(MTimeNs(Frame(out, i)), finished[i]) << "re-rendered " << i;
    }
    ExpectSamePixels(Frame(out, i), Frame(Out(), i));  // every frame whole and right
  }
  EXPECT_FALSE(fs::exists(Frame(out, missing) + ".tmp.99999.0"));
  // The kept records are the original ones.
  EXPECT_EQ(Comparable(m["frames"]), Comparable(ReadJson(Out() + "/manifest.json")["frames"]));

  // Resuming a complete run renders nothing; a changed job renders everything again.
  const test::CmdResult again = RunXmpvo(args + " --resume");
  ASSERT_EQ(again.status, 0) << again.out;
  EXPECT_EQ(ReadJson(out + "/manifest.json")["totals"]["rendered"], 0);
  const std::string changed = WriteJob(Folder("changed"), R"(, "sort": {"grid": 7})");
  const test::CmdResult other =
      RunXmpvo("run " + changed + " --out " + out + " --threads 1 --resume");
  ASSERT_EQ(other.status, 0) << other.out;
  EXPECT_EQ(ReadJson(out + "/manifest.json")["totals"]["rendered"], kFrames);
}

TEST_F(RunCli, InterruptFinishesFramesInFlightAndWritesTheManifest) {
  ASSERT_EQ(result_->status, 0) << result_->out;
  const std::string out = Folder("interrupted");
  const test::CmdResult r =
      RunXmpvo("run " + *job_ + " --out " + out + " --threads 1", "XMPVO_TEST_STOP_AFTER=int:2");
  EXPECT_EQ(r.status, 130) << r.out;
  EXPECT_NE(r.out.find("interrupted"), std::string::npos) << r.out;
  const json m = ReadJson(out + "/manifest.json");
  EXPECT_TRUE(m["interrupted"].get<bool>());
  EXPECT_FALSE(m["complete"].get<bool>());
  const size_t listed = m["frames"].size();
  EXPECT_GE(listed, 2u);
  EXPECT_LT(listed, size_t(kFrames));
  for (const json& f : m["frames"]) {
    EXPECT_EQ(f["status"], "ok");
    ExpectSamePixels(out + "/" + f["file"].get<std::string>(),
                     Out() + "/" + f["file"].get<std::string>());
  }
  const test::CmdResult resumed =
      RunXmpvo("run " + *job_ + " --out " + out + " --threads 1 --resume");
  ASSERT_EQ(resumed.status, 0) << resumed.out;
  EXPECT_EQ(ReadJson(out + "/manifest.json")["totals"]["resumed"], listed);
}

TEST_F(RunCli, FrameRangesMergedEqualOneRun) {
  ASSERT_EQ(result_->status, 0) << result_->out;
  const std::string out = Folder("parts");
  const std::string base = "run " + *job_ + " --out " + out + " --threads 2 --frames ";
  for (const char* part : {"0:3", "3:6:2", "4:6:2"}) {
    const test::CmdResult r = RunXmpvo(base + part);
    ASSERT_EQ(r.status, 0) << part << ": " << r.out;
  }
  EXPECT_FALSE(fs::exists(out + "/manifest.json"));
  const std::string a = out + "/manifest_frames_0-3.json",
                    b = out + "/manifest_frames_3-6_step2.json",
                    c = out + "/manifest_frames_4-6_step2.json";
  for (const std::string& p : {a, b, c}) {
    ASSERT_TRUE(fs::exists(p)) << p;
    EXPECT_FALSE(ReadJson(p)["complete"].get<bool>());
  }
  const test::CmdResult merged =
      RunXmpvo("merge-manifests " + c + " " + a + " " + b + " --out " + out + "/manifest.json");
  ASSERT_EQ(merged.status, 0) << merged.out;
  EXPECT_NE(merged.out.find("(complete)"), std::string::npos) << merged.out;
  const json m = ReadJson(out + "/manifest.json");
  const json one = ReadJson(Out() + "/manifest.json");
  EXPECT_TRUE(m["complete"].get<bool>());
  EXPECT_EQ(m["job_hash"], one["job_hash"]);
  EXPECT_EQ(m["merged_from"].size(), 3u);
  EXPECT_EQ(m["totals"]["ok"], one["totals"]["ok"]);
  EXPECT_EQ(m["totals"]["violating_rays"], one["totals"]["violating_rays"]);
  EXPECT_EQ(Comparable(m["frames"]), Comparable(one["frames"]));
  for (int i = 0; i < kFrames; ++i) ExpectSamePixels(Frame(out, i), Frame(Out(), i));

  // Manifests of different jobs are not merged.
  const std::string other_dir = Folder("other_job");
  const std::string other = WriteJob(other_dir, R"(, "sort": {"grid": 9})");
  ASSERT_EQ(RunXmpvo("run " + other + " --out " + other_dir + "/o --frames 0:1").status, 0);
  const test::CmdResult refused = RunXmpvo("merge-manifests " + a + " " + other_dir +
                                           "/o/manifest_frames_0-1.json --out " + out + "/x.json");
  EXPECT_EQ(refused.status, 2) << refused.out;
  EXPECT_NE(refused.out.find("different jobs"), std::string::npos) << refused.out;
  EXPECT_FALSE(fs::exists(out + "/x.json"));
}

TEST_F(RunCli, AFailedFrameIsRecordedAndTheOthersAreKept) {
  const std::string out = Folder("failing");
  fs::create_directories(Frame(out, 2));  // a folder where frame 2 should go: rename fails
  const test::CmdResult r = RunXmpvo("run " + *job_ + " --out " + out + " --threads 2");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("frame 2 FAILED"), std::string::npos) << r.out;
  const json m = ReadJson(out + "/manifest.json");
  EXPECT_EQ(m["totals"]["failed"], 1);
  EXPECT_EQ(m["totals"]["ok"], kFrames - 1);
  EXPECT_FALSE(m["complete"].get<bool>());
  EXPECT_EQ(m["frames"][2]["status"], "failed");
  EXPECT_NE(m["frames"][2]["reason"].get<std::string>().find("frame_0002.exr"), std::string::npos);
  for (int i = 0; i < kFrames; ++i)
    if (i != 2) ExpectSamePixels(Frame(out, i), Frame(Out(), i));
}

TEST(RunCliAudit, ViolationsExit3AndAreRecordedUnlessNotFatal) {
  // From inside the cheese nearly every ray crosses many cells: centroid order is caught.
  const std::string dir = Folder("violations");
  const std::string job = dir + "/centroid.json";
  std::ofstream(job) << R"({"mesh": "builtin:cheese,cells=3000", "sort": {"method": "centroid"},
    "camera": {"frames": 3, "keyframes": [{"eye": [5.1, 4.3, 4.7], "target": [0, 0, 0]},
                                          {"eye": [5.1, 4.3, 4.7], "target": [9, 8, 0]}]},
    "render": {"size": [48, 32]}, "audit": {"every": 2}})";
  const test::CmdResult r = RunXmpvo("run " + job + " --out " + dir + "/out --threads 2");
  EXPECT_EQ(r.status, 3) << r.out;
  const json m = ReadJson(dir + "/out/manifest.json");
  EXPECT_EQ(m["totals"]["ok"], 3);  // every frame is still written
  EXPECT_EQ(m["totals"]["audited"], 2);
  EXPECT_TRUE(m["frames"][1]["audit"].is_null());  // every 2nd frame: 0 and 2
  EXPECT_GT(m["totals"]["violating_rays"].get<uint64_t>(), 0u);
  for (int i = 0; i < 3; ++i)
    EXPECT_TRUE(fs::exists(dir + "/out/" + m["frames"][i]["file"].get<std::string>()));

  json lenient_job = json::parse(std::ifstream(job));
  lenient_job["audit"]["fail_on_violation"] = false;
  std::ofstream(dir + "/lenient.json") << lenient_job;
  const test::CmdResult lenient = RunXmpvo("run " + dir + "/lenient.json --out " + dir + "/out2");
  EXPECT_EQ(lenient.status, 0) << lenient.out;
}

TEST(RunCliAudit, CheckPrintsTheResolvedJobAndWritesNothing) {
  const std::string dir = Folder("check");
  const std::string job = WriteJob(dir);
  const test::CmdResult r = test::Xmpvo("run " + job + " --out " + dir + "/out --check");
  ASSERT_EQ(r.status, 0) << r.out;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["num_frames"], kFrames);
  EXPECT_EQ(j["job"]["camera"]["orbit"]["elevation"], 25.0);
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

}  // namespace
}  // namespace xmpvo
