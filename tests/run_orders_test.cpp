// SPDX-License-Identifier: Apache-2.0
// `xmpvo run` with output.orders: one .npy order per frame with its sidecar, orders-only jobs
// (render.renderer "none": no image, the audit still runs), the same orders as a rendering
// job and as `xmpvo sort`, and --resume after a kill keeping exactly the complete orders of
// this job (a truncated order, a missing sidecar or another job's files are redone).
#include <sys/stat.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/io/file_bytes.h"
#include "engine/io/mesh_io.h"
#include "engine/sort/order_file.h"
#include "run_test_util.h"
#include "test_folder.h"
#include "test_paths.h"

namespace xmpvo {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::ReadJson;

constexpr int kFrames = 6;

std::string Folder(const std::string& name) { return test::Folder("run_orders/" + name); }

// The tiny orbit of run_cli_test, every frame audited; `extra` adds keys.
std::string WriteJob(const std::string& dir, const std::string& render, const std::string& output) {
  const std::string path = dir + "/orders.json";
  std::ofstream(path) << R"({"mesh": "builtin:cheese,cells=3000",
    "camera": {"frames": )"
                      << kFrames << R"(, "orbit": {"elevation": 25}},
    "render": {"size": [64, 48], "pixel_type": "float")"
                      << render << R"(}, "output": {)" << output << "}}";
  return path;
}

std::string OrderName(int i) {
  char name[32];
  std::snprintf(name, sizeof name, "order_%04d.npy", i);
  return name;
}

std::string Bytes(const std::string& path) {
  Result<std::string> b = ReadFileBytes(path);
  EXPECT_TRUE(b.ok()) << b.message();
  return b.ok() ? b.value() : "";
}

int64_t MTimeNs(const std::string& path) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return -1;
  return int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
}

std::string Vec(const json& v) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g", v[0].get<double>(), v[1].get<double>(),
                v[2].get<double>());
  return buf;
}

// One orders-only run shared by the tests below.
class RunOrders : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(Folder("only"));
    job_ = new std::string(WriteJob(*dir_, R"(, "renderer": "none")", R"("orders": true)"));
    result_ = new test::CmdResult(
        test::Xmpvo("run " + *job_ + " --out " + *dir_ + "/out --threads 2", true));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete job_;
    delete result_;
  }
  static std::string Out() { return *dir_ + "/out"; }
  static std::string* dir_;
  static std::string* job_;
  static test::CmdResult* result_;
};
std::string* RunOrders::dir_ = nullptr;
std::string* RunOrders::job_ = nullptr;
test::CmdResult* RunOrders::result_ = nullptr;

TEST_F(RunOrders, OrdersOnlyJobWritesOrdersSidecarsAndAuditedRecords) {
  ASSERT_EQ(result_->status, 0) << result_->out;
  const json m = ReadJson(Out() + "/manifest.json");
  EXPECT_TRUE(m["complete"].get<bool>());
  EXPECT_EQ(m["job"]["render"]["renderer"], "none");
  EXPECT_EQ(m["job"]["output"]["orders"], "order_%04d.npy");
  EXPECT_EQ(m["totals"]["audited"], kFrames);
  EXPECT_EQ(m["totals"]["violating_rays"], 0);
  size_t npy = 0, sidecars = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(Out())) {
    const std::string name = e.path().filename().string();
    npy += e.path().extension() == ".npy";
    sidecars += name.size() > 9 && name.compare(name.size() - 9, 9, ".npy.json") == 0;
    EXPECT_NE(e.path().extension(), ".exr") << name;
    EXPECT_EQ(name.find(".tmp."), std::string::npos) << name;
  }
  EXPECT_EQ(npy, size_t(kFrames));
  EXPECT_EQ(sidecars, size_t(kFrames));

  Result<TetMesh> mesh = LoadMesh("builtin:cheese,cells=3000");
  ASSERT_TRUE(mesh.ok());
  for (int i = 0; i < kFrames; ++i) {
    const json& f = m["frames"][i];
    EXPECT_EQ(f["order"], OrderName(i));
    EXPECT_EQ(f["file"], OrderName(i));
    EXPECT_EQ(f["render_ms"], 0);
    EXPECT_EQ(f["cell_fragments"], 0);
    EXPECT_GT(f["mpvo_arcs"].get<uint64_t>(), 0u);
    ASSERT_TRUE(f["audit"].is_object());
    EXPECT_EQ(f["audit"]["violating_rays"], 0);
    EXPECT_GT(f["audit"]["rays_hit"].get<uint64_t>(), 0u);
    // Every cell once, and the sidecar names this job and frame.
    Result<std::vector<uint32_t>> order = ReadOrderFile(mesh.value(), Out() + "/" + OrderName(i));
    ASSERT_TRUE(order.ok()) << order.message();
    EXPECT_EQ(order->size(), mesh->num_tets());
    const json side = ReadJson(Out() + "/" + OrderName(i) + ".json");
    EXPECT_EQ(side["job_hash"], m["job_hash"]);
    EXPECT_EQ(side["frame"], i);
    EXPECT_EQ(side["record"]["mpvo_arcs"], f["mpvo_arcs"]);
  }
}

TEST_F(RunOrders, SameOrdersAsARenderingJobAndAsXmpvoSort) {
  ASSERT_EQ(result_->status, 0) << result_->out;
  const std::string dir = Folder("with_images");
  const std::string job = WriteJob(dir, "", R"("orders": true, "png": true)");
  const test::CmdResult r = test::Xmpvo("run " + job + " --out " + dir + "/out --threads 1", true);
  ASSERT_EQ(r.status, 0) << r.out;
  const json m = ReadJson(dir + "/out/manifest.json");
  for (int i = 0; i < kFrames; ++i) {
    EXPECT_TRUE(fs::exists(dir + "/out/" + m["frames"][i]["file"].get<std::string>()));
    EXPECT_EQ(m["frames"][i]["order"], OrderName(i));
    EXPECT_EQ(Bytes(dir + "/out/" + OrderName(i)), Bytes(Out() + "/" + OrderName(i))) << i;
  }
  // `xmpvo sort --out FILE.npy` with frame 2's camera writes the same bytes, and `xmpvo
  // audit` reads the job's order and finds it exact.
  const json& cam = m["frames"][2]["camera"];
  char view[512];
  std::snprintf(view, sizeof view, " --eye %s --target %s --up %s --fov %.17g --size %dx%d",
                Vec(cam["eye"]).c_str(), Vec(cam["target"]).c_str(), Vec(cam["up"]).c_str(),
                cam["fov"].get<double>(), cam["size"][0].get<int>(), cam["size"][1].get<int>());
  const std::string npy = dir + "/sort.npy";
  const test::CmdResult sorted =
      test::Xmpvo("sort builtin:cheese,cells=3000" + std::string(view) + " --out " + npy);
  ASSERT_EQ(sorted.status, 0) << sorted.out;
  EXPECT_EQ(Bytes(npy), Bytes(Out() + "/" + OrderName(2)));
  const test::CmdResult audited =
      test::Xmpvo("audit builtin:cheese,cells=3000" + std::string(view) + " --order " + Out() +
                  "/" + OrderName(2) + " --json");
  ASSERT_EQ(audited.status, 0) << audited.out;
  EXPECT_EQ(json::parse(audited.out)["violating_rays"], 0);
}

TEST_F(RunOrders, AKilledRunResumesKeepingOnlyCompleteOrdersOfThisJob) {
  ASSERT_EQ(result_->status, 0) << result_->out;
  const std::string out = Folder("killed") + "/out";
  const std::string args = "run " + *job_ + " --out " + out + " --threads 1";
  const test::CmdResult killed = test::Xmpvo(args, true, "XMPVO_TEST_STOP_AFTER=kill:3");
  EXPECT_TRUE(killed.status == -1 || killed.status == 137) << killed.status << killed.out;
  EXPECT_FALSE(fs::exists(out + "/manifest.json"));
  std::map<int, int64_t> kept;
  for (int i = 0; i < kFrames; ++i)
    if (fs::exists(out + "/" + OrderName(i) + ".json")) kept[i] = MTimeNs(out + "/" + OrderName(i));
  ASSERT_GE(kept.size(), 3u);
  ASSERT_LT(kept.size(), size_t(kFrames));
  // Damage two of the finished frames: one order truncated (its sidecar still there), one
  // sidecar lost (its order still there); and a temporary file a kill mid-write leaves.
  auto it = kept.begin();
  const int truncated = it->first;
  fs::resize_file(out + "/" + OrderName(truncated), 100);
  const int unsided = (++it)->first;
  fs::remove(out + "/" + OrderName(unsided) + ".json");
  kept.erase(truncated);
  kept.erase(unsided);
  int missing = -1;
  for (int i = kFrames - 1; i >= 0; --i)
    if (!kept.count(i) && i != truncated && i != unsided) missing = i;
  ASSERT_GE(missing, 0);
  std::ofstream(out + "/" + OrderName(missing) + ".tmp.99999") << "half an order";

  const test::CmdResult resumed = test::Xmpvo(args + " --resume", true);
  ASSERT_EQ(resumed.status, 0) << resumed.out;
  EXPECT_NE(resumed.out.find("incomplete or damaged order " + OrderName(truncated)),
            std::string::npos)
      << resumed.out;
  EXPECT_NE(resumed.out.find("without a readable " + OrderName(unsided) + ".json"),
            std::string::npos)
      << resumed.out;
  const json m = ReadJson(out + "/manifest.json");
  EXPECT_TRUE(m["complete"].get<bool>());
  EXPECT_EQ(m["totals"]["resumed"], kept.size());
  for (int i = 0; i < kFrames; ++i) {
    EXPECT_EQ(m["frames"][i]["resumed"].get<bool>(), kept.count(i) > 0) << i;
    EXPECT_EQ(m["frames"][i]["order"], OrderName(i));
    if (kept.count(i)) {
      EXPECT_EQ(MTimeNs(out + "/" + OrderName(i)), kept[i]) << "redone " << i;
    }
    EXPECT_EQ(Bytes(out + "/" + OrderName(i)), Bytes(Out() + "/" + OrderName(i))) << i;
  }
  EXPECT_FALSE(fs::exists(out + "/" + OrderName(missing) + ".tmp.99999"));
  // The kept records are the original ones.
  EXPECT_EQ(test::Comparable(m["frames"]),
            test::Comparable(ReadJson(Out() + "/manifest.json")["frames"]));

  // Another job's orders in the folder (same names) are all redone.
  const std::string other = Folder("other_job") + "/other.json";
  std::ofstream(other) << R"({"mesh": "builtin:cheese,cells=3000", "sort": {"grid": 7},
    "camera": {"frames": )"
                       << kFrames << R"(, "orbit": {"elevation": 25}},
    "render": {"size": [64, 48], "renderer": "none"}, "output": {"orders": true}})";
  const test::CmdResult redo = test::Xmpvo("run " + other + " --out " + out + " --resume", true);
  ASSERT_EQ(redo.status, 0) << redo.out;
  EXPECT_NE(redo.out.find("with an order from another job"), std::string::npos) << redo.out;
  EXPECT_EQ(ReadJson(out + "/manifest.json")["totals"]["resumed"], 0);
}

// Coherent sorting (--coherent) hands each frame a state that sorted some other frame: which
// one depends on the threads, the frames in flight and the frame range, the orders must not.
TEST_F(RunOrders, OrdersDoNotDependOnThreadsFramesInFlightOrRange) {
  ASSERT_EQ(result_->status, 0) << result_->out;
  int part = 0;
  for (const char* args : {" --coherent --threads 1 --frames 1:6:2",
                           " --coherent --threads 2 --frames 0:6:3", " --coherent --threads 2"}) {
    const std::string out = Folder("chunks_" + std::to_string(part++));
    const test::CmdResult r = test::Xmpvo("run " + *job_ + " --out " + out + args, true);
    ASSERT_EQ(r.status, 0) << r.out;
    size_t compared = 0;
    for (int i = 0; i < kFrames; ++i)
      if (fs::exists(out + "/" + OrderName(i))) {
        EXPECT_EQ(Bytes(out + "/" + OrderName(i)), Bytes(Out() + "/" + OrderName(i)))
            << args << ": frame " << i;
        ++compared;
      }
    EXPECT_GE(compared, 2u) << args;
  }
}

TEST_F(RunOrders, AnImageWithoutItsOrderIsRedone) {
  const std::string dir = Folder("image_kept");
  const std::string job = WriteJob(dir, "", R"("orders": true)");
  const std::string args = "run " + job + " --out " + dir + "/out --threads 1 --frames 0:2";
  ASSERT_EQ(test::Xmpvo(args, true).status, 0);
  fs::remove(dir + "/out/" + OrderName(1));
  const test::CmdResult r = test::Xmpvo(args + " --resume", true);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("without its order " + OrderName(1)), std::string::npos) << r.out;
  const json m = ReadJson(dir + "/out/manifest_frames_0-2.json");
  EXPECT_TRUE(m["frames"][0]["resumed"].get<bool>());
  EXPECT_FALSE(m["frames"][1]["resumed"].get<bool>());
  EXPECT_TRUE(fs::exists(dir + "/out/" + OrderName(1)));
}

}  // namespace
}  // namespace xmpvo
