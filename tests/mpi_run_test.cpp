// SPDX-License-Identifier: Apache-2.0
// `xmpvo run` under mpirun (jobs/flythrough/mpi_frame_dispatcher.h) against a single-process run of
// the same tiny job: two ranks render every frame with identical pixels and rank 0's
// manifest lists them all; a killed rank leaves only whole frames and --resume completes
// them; interrupted ranks still get a manifest; a bad job exits 2 on every rank without
// hanging, also when only one rank finds it bad. Skipped when xmpvo was built without MPI
// or mpirun is not on PATH. Also, without MPI: the manifest's `ranks`.
//
// How mpirun is started (Debian 12's Open MPI 4.1, here and in a fresh CI container):
//   --allow-run-as-root   CI and this machine run the tests as root;
//   --oversubscribe       two ranks even where fewer cores or slots are counted;
//   --mca plm isolated    start the ranks on this machine without ssh: openmpi-bin only
//                         recommends openssh-client, and without an ssh or rsh agent
//                         mpirun refuses to start at all;
//   OMPI_MCA_btl_vader_single_copy_mechanism=none
//                         containers may forbid the cross-process memory reads (CMA) that
//                         shared-memory transfers of large messages use;
//   timeout 120 ... </dev/null (600 under AddressSanitizer)
//                         a hang fails the test instead of blocking CI; mpirun forwards
//                         stdin to rank 0.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "jobs/flythrough/manifest.h"
#include "jobs/flythrough/mpi_launch.h"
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

constexpr int kFrames = 10;

// Each suite's folders under the process's test folder (test_folder.h).
std::string Folder(const std::string& name) { return test::Folder("mpi_run/" + name); }

std::string Frame(const std::string& folder, int i) {
  char name[32];
  std::snprintf(name, sizeof name, "/frame_%04d.exr", i);
  return folder + name;
}

// A cheese orbit, every frame audited (the default), 1 thread per process.
std::string WriteJob(const std::string& dir, const std::string& name = "tiny.json",
                     const std::string& mesh = "\"builtin:cheese,cells=3000\"") {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << R"({"mesh": )" << mesh << R"(,
    "camera": {"frames": )"
                      << kFrames << R"(, "orbit": {"elevation": 25}},
    "render": {"size": [64, 48], "pixel_type": "float"}, "threads": 1})";
  return path;
}

std::string ReadText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

bool OnPath(const std::string& program) {
  return std::system(("command -v " + program + " >/dev/null 2>&1").c_str()) == 0;
}

struct MpiResult {
  int status = -1;  // mpirun's exit status; 124 when `timeout` ended it
  std::string out, err;
};

#if defined(__SANITIZE_ADDRESS__)
// The sanitizer build (README, Reliability): Open MPI's libraries keep no frame pointers,
// so ASan's fast unwinder cuts the stacks of their allocations short and .ci/lsan.supp
// cannot attribute the leaks Open MPI leaves at exit to them; the slow unwinder sees each
// stack whole. It costs time per allocation, hence the longer limit.
constexpr const char* kRankEnv = " ASAN_OPTIONS=\"$ASAN_OPTIONS:fast_unwind_on_malloc=0\"";
constexpr const char* kTimeout = "600";
#else
constexpr const char* kRankEnv = "";
constexpr const char* kTimeout = "120";
#endif

// `mpirun ... LAUNCH` where LAUNCH is "-np 2 XMPVO ARGS" or an MPMD line; `env` goes in
// front (e.g. "XMPVO_TEST_STOP_AFTER=kill:2"; local ranks inherit mpirun's environment).
MpiResult Mpirun(const std::string& launch, const std::string& env = "") {
  static int calls = 0;
  const std::string err =
      (test::ProcessRoot() / ("mpirun_" + std::to_string(++calls) + ".err")).string();
  const std::string cmd = env + kRankEnv + " OMPI_MCA_btl_vader_single_copy_mechanism=none timeout " +
                          kTimeout + " mpirun --allow-run-as-root --oversubscribe --mca plm isolated " +
                          launch + " </dev/null 2>" + err;
  MpiResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.err = ReadText(err);
  return r;
}

MpiResult MpirunXmpvo(int ranks, const std::string& args, const std::string& env = "") {
  return Mpirun("-np " + std::to_string(ranks) + " " + test::XmpvoBinary() + " " + args, env);
}

std::string Describe(const MpiResult& r) {
  return "status " + std::to_string(r.status) + "\nstdout:\n" + r.out + "\nstderr:\n" + r.err;
}

// One single-process reference run per test process.
class MpiRun : public testing::Test {
 protected:
  // Why the mpirun cases cannot run here ("" when they can).
  static std::string Unavailable() {
#if !XMPVO_HAVE_MPI
    return "xmpvo was built without MPI (XMPVO_WITH_MPI=OFF or no libopenmpi-dev)";
#endif
    if (!OnPath("mpirun")) return "mpirun is not on PATH (Debian: openmpi-bin)";
    return "";
  }
  static void SetUpTestSuite() {
    dir_ = new std::string(Folder("reference"));
    job_ = new std::string(WriteJob(*dir_));
    reference_ = new test::CmdResult();
    if (Unavailable().empty()) *reference_ = test::Xmpvo("run " + *job_ + " --out " + Ref(), true);
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete job_;
    delete reference_;
  }
  void SetUp() override {
    if (const std::string why = Unavailable(); !why.empty()) GTEST_SKIP() << why;
    ASSERT_EQ(reference_->status, 0) << reference_->out;
  }
  static std::string Ref() { return *dir_ + "/ref"; }
  static void ExpectFramesLikeTheReference(const std::string& out) {
    for (int i = 0; i < kFrames; ++i) ExpectSamePixels(Frame(out, i), Frame(Ref(), i));
  }
  static std::string* dir_;
  static std::string* job_;
  static test::CmdResult* reference_;
};
std::string* MpiRun::dir_ = nullptr;
std::string* MpiRun::job_ = nullptr;
test::CmdResult* MpiRun::reference_ = nullptr;

TEST_F(MpiRun, TwoRanksRenderEveryFrameLikeOneProcess) {
  const std::string out = Folder("two_ranks");
  const MpiResult r = MpirunXmpvo(2, "run " + *job_ + " --out " + out + " --json");
  ASSERT_EQ(r.status, 0) << Describe(r);
  // Only rank 0 prints: one summary object on stdout.
  const json summary = json::parse(r.out);
  EXPECT_EQ(summary["exit_status"], 0);
  EXPECT_TRUE(summary["complete"].get<bool>());
  EXPECT_EQ(summary["totals"]["rendered"], kFrames);

  const json m = ReadJson(out + "/manifest.json");
  EXPECT_TRUE(m["complete"].get<bool>());
  EXPECT_EQ(m["machine"]["ranks"], 2);
  ASSERT_EQ(m["machine"]["per_rank"].size(), 2u);
  ASSERT_EQ(m["frames"].size(), size_t(kFrames));
  int by_rank[2] = {0, 0};
  for (const json& f : m["frames"]) {
    ASSERT_TRUE(f.contains("rank")) << f;
    const int rank = f["rank"];
    ASSERT_TRUE(rank == 0 || rank == 1) << rank;
    ++by_rank[rank];
  }
  EXPECT_GT(by_rank[0], 0) << "rank 0 rendered nothing";
  EXPECT_GT(by_rank[1], 0) << "rank 1 rendered nothing";
  for (int k = 0; k < 2; ++k) {
    const json& pr = m["machine"]["per_rank"][k];
    EXPECT_EQ(pr["rank"], k);
    EXPECT_EQ(pr["frames"], by_rank[k]);
    EXPECT_EQ(pr["threads"], 1);
    EXPECT_FALSE(pr["interrupted"].get<bool>());
  }
  // The same frames, records and pixels as one process; nothing else in the folder.
  EXPECT_EQ(m["job_hash"], ReadJson(Ref() + "/manifest.json")["job_hash"]);
  EXPECT_EQ(Comparable(m["frames"]), Comparable(ReadJson(Ref() + "/manifest.json")["frames"]));
  ExpectFramesLikeTheReference(out);
  size_t files = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == "manifest.json" || e.path().extension() == ".exr") << name;
    ++files;
  }
  EXPECT_EQ(files, size_t(kFrames) + 1);
}

TEST_F(MpiRun, AKilledRankLeavesWholeFramesAndResumeCompletesThem) {
  const std::string out = Folder("killed");
  const std::string args = "run " + *job_ + " --out " + out;
  // Each rank SIGKILLs itself right after writing its second frame; mpirun ends the job.
  const MpiResult killed = MpirunXmpvo(2, args + " --quiet", "XMPVO_TEST_STOP_AFTER=kill:2");
  EXPECT_NE(killed.status, 0) << Describe(killed);
  EXPECT_NE(killed.status, 124) << "mpirun hung after a rank died\n" << Describe(killed);
  EXPECT_FALSE(fs::exists(out + "/manifest.json"));
  std::set<int> written;
  for (int i = 0; i < kFrames; ++i) {
    if (!fs::exists(Frame(out, i))) continue;
    written.insert(i);
    ExpectSamePixels(Frame(out, i), Frame(Ref(), i));  // whole, never truncated
  }
  ASSERT_GE(written.size(), 2u);
  ASSERT_LT(written.size(), size_t(kFrames));

  const MpiResult resumed = MpirunXmpvo(2, args + " --resume --json");
  ASSERT_EQ(resumed.status, 0) << Describe(resumed);
  const json m = ReadJson(out + "/manifest.json");
  EXPECT_TRUE(m["complete"].get<bool>());
  EXPECT_EQ(m["totals"]["resumed"], written.size());
  EXPECT_EQ(m["totals"]["rendered"], kFrames - written.size());
  for (int i = 0; i < kFrames; ++i)
    EXPECT_EQ(m["frames"][i]["resumed"].get<bool>(), written.count(i) > 0) << i;
  ExpectFramesLikeTheReference(out);
  for (const fs::directory_entry& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
}

TEST_F(MpiRun, InterruptedRanksFinishTheirFramesAndRankZeroWritesTheManifest) {
  const std::string out = Folder("interrupted");
  // Each rank raises SIGINT on itself after its first frame, as Ctrl-C (SIGTERM from
  // mpirun, SIGINT from srun) would.
  const MpiResult r =
      MpirunXmpvo(2, "run " + *job_ + " --out " + out, "XMPVO_TEST_STOP_AFTER=int:1");
  EXPECT_EQ(r.status, 130) << Describe(r);
  const json m = ReadJson(out + "/manifest.json");
  EXPECT_TRUE(m["interrupted"].get<bool>());
  EXPECT_FALSE(m["complete"].get<bool>());
  const size_t listed = m["frames"].size();
  EXPECT_GE(listed, 2u);  // one per rank at least
  EXPECT_LT(listed, size_t(kFrames));
  for (const json& f : m["frames"]) {
    EXPECT_EQ(f["status"], "ok");
    ExpectSamePixels(out + "/" + f["file"].get<std::string>(),
                     Ref() + "/" + f["file"].get<std::string>());
  }
  // A single process finishes what the ranks left.
  const test::CmdResult resumed = test::Xmpvo("run " + *job_ + " --out " + out + " --resume", true);
  ASSERT_EQ(resumed.status, 0) << resumed.out;
  const json done = ReadJson(out + "/manifest.json");
  EXPECT_EQ(done["totals"]["resumed"], listed);
  EXPECT_EQ(done["machine"]["ranks"], 1);
  ExpectFramesLikeTheReference(out);
}

TEST_F(MpiRun, ABadJobExits2OnEveryRankWithoutHanging) {
  const std::string dir = Folder("bad");
  std::ofstream(dir + "/bad.json") << R"({"mesh": "builtin:cheese,cells=3000",
    "render": {"sise": [64, 48]}})";
  const MpiResult r = MpirunXmpvo(2, "run " + dir + "/bad.json --out " + dir + "/out");
  EXPECT_EQ(r.status, 2) << Describe(r);
  // Rank 0 alone says it, once.
  const size_t at = r.err.find("render.sise: unknown key");
  ASSERT_NE(at, std::string::npos) << Describe(r);
  EXPECT_EQ(r.err.find("render.sise: unknown key", at + 1), std::string::npos) << Describe(r);
  EXPECT_FALSE(fs::exists(dir + "/out"));

  // Found only after the mesh is loaded: a field the mesh does not have.
  const std::string field =
      WriteJob(dir, "field.json", R"({"path": "builtin:cheese,cells=3000", "field": "nope"})");
  const MpiResult f = MpirunXmpvo(2, "run " + field + " --out " + dir + "/out");
  EXPECT_EQ(f.status, 2) << Describe(f);
  EXPECT_NE(f.err.find("no scalar field 'nope'"), std::string::npos) << Describe(f);
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

TEST_F(MpiRun, OneRankRefusingItsJobStopsEveryRank) {
  // Two programs in one MPI job (mpirun's MPMD form): rank 0 gets the good job, rank 1 a
  // job whose field its mesh lacks, so only rank 1 fails setup.
  const std::string dir = Folder("one_bad_rank");
  const std::string field =
      WriteJob(dir, "field.json", R"({"path": "builtin:cheese,cells=3000", "field": "nope"})");
  const std::string x = test::XmpvoBinary();
  const MpiResult r = Mpirun("-np 1 " + x + " run " + *job_ + " --out " + dir + "/out : -np 1 " +
                             x + " run " + field + " --out " + dir + "/out");
  EXPECT_EQ(r.status, 2) << Describe(r);
  EXPECT_NE(r.err.find("xmpvo: error: rank 1: " + field + ": mesh.field"), std::string::npos)
      << Describe(r);
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

TEST(MpiManifest, ASingleProcessRunHasOneRankAndOldManifestsReadAsOne) {
  const std::string dir = Folder("single");
  const std::string job = WriteJob(dir);
  const test::CmdResult r = test::Xmpvo("run " + job + " --out " + dir + "/out --frames 0:2", true);
  ASSERT_EQ(r.status, 0) << r.out;
  json m = ReadJson(dir + "/out/manifest_frames_0-2.json");
  EXPECT_EQ(m["machine"]["ranks"], 1);
  EXPECT_FALSE(m["machine"].contains("per_rank"));
  for (const json& f : m["frames"]) EXPECT_FALSE(f.contains("rank"));

  // Written before `ranks` existed.
  m["machine"].erase("ranks");
  Result<Manifest> old = ManifestFromJson(m, "old.json");
  ASSERT_TRUE(old.ok()) << old.message();
  EXPECT_EQ(old->ranks, 1u);
  EXPECT_TRUE(old->per_rank.empty());

  // And a manifest of several ranks reads back what it says.
  Manifest several = old.value();
  several.ranks = 2;
  several.per_rank = {RankInfo{0, "a", 2, 1, 0.5, false}, RankInfo{1, "b", 2, 1, 0.25, true}};
  several.frames[1].rank = 1;
  Result<Manifest> back = ManifestFromJson(json::parse(ManifestJson(several).dump()), "x.json");
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back->ranks, 2u);
  ASSERT_EQ(back->per_rank.size(), 2u);
  EXPECT_EQ(back->per_rank[1].host, "b");
  EXPECT_TRUE(back->per_rank[1].interrupted);
  EXPECT_FALSE(back->frames[0].rank.has_value());
  EXPECT_EQ(back->frames[1].rank, std::optional<uint32_t>(1));
  json broken = ManifestJson(several);
  broken["machine"]["per_rank"][1].erase("frames");
  const Result<Manifest> refused = ManifestFromJson(broken, "x.json");
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("x.json: machine.per_rank[1].frames: missing"),
            std::string::npos)
      << refused.message();
}

// Sets the launcher variables of one case and clears the others; restores them all after.
class LaunchEnvironment {
 public:
  explicit LaunchEnvironment(std::initializer_list<std::pair<const char*, const char*>> set) {
    for (const char* name : kNames) {
      const char* v = std::getenv(name);
      saved_.emplace_back(name, v ? std::optional<std::string>(v) : std::nullopt);
      unsetenv(name);
    }
    for (const auto& [name, value] : set) setenv(name, value, 1);
  }
  ~LaunchEnvironment() {
    for (const auto& [name, value] : saved_) {
      if (value)
        setenv(name, value->c_str(), 1);
      else
        unsetenv(name);
    }
  }

 private:
  static constexpr const char* kNames[] = {
      "OMPI_COMM_WORLD_SIZE", "OMPI_COMM_WORLD_RANK", "PMI_SIZE", "PMI_RANK", "PMIX_RANK",
      "SLURM_STEP_NUM_TASKS", "SLURM_PROCID"};
  std::vector<std::pair<const char*, std::optional<std::string>>> saved_;
};

TEST(MpiLaunch, ReadsEveryLauncherFromTheEnvironment) {
  {
    LaunchEnvironment env({});
    EXPECT_FALSE(DetectMpiLaunch().launched);  // a plain xmpvo never initialises MPI
    EXPECT_EQ(DetectMpiLaunch().unmanaged_tasks, 0u);
  }
  {
    LaunchEnvironment env({{"OMPI_COMM_WORLD_SIZE", "4"}, {"OMPI_COMM_WORLD_RANK", "3"}});
    const MpiLaunch l = DetectMpiLaunch();
    EXPECT_TRUE(l.launched);
    EXPECT_EQ(l.size, 4u);
    EXPECT_EQ(l.rank, 3u);
    EXPECT_EQ(l.by, "OMPI_COMM_WORLD_RANK");
  }
  {
    LaunchEnvironment env({{"PMI_SIZE", "2"}, {"PMI_RANK", "1"}});
    const MpiLaunch l = DetectMpiLaunch();
    EXPECT_TRUE(l.launched);
    EXPECT_EQ(l.size, 2u);
    EXPECT_EQ(l.rank, 1u);
  }
  {  // srun --mpi=pmix: no size variable of PMIx's own
    LaunchEnvironment env({{"PMIX_RANK", "5"}, {"SLURM_STEP_NUM_TASKS", "8"}});
    const MpiLaunch l = DetectMpiLaunch();
    EXPECT_TRUE(l.launched);
    EXPECT_EQ(l.size, 8u);
    EXPECT_EQ(l.rank, 5u);
  }
  {  // srun --mpi=none: tasks that cannot talk to each other
    LaunchEnvironment env({{"SLURM_STEP_NUM_TASKS", "3"}, {"SLURM_PROCID", "0"}});
    const MpiLaunch l = DetectMpiLaunch();
    EXPECT_FALSE(l.launched);
    EXPECT_EQ(l.unmanaged_tasks, 3u);
  }
  {  // a one-task srun step is just a process
    LaunchEnvironment env({{"SLURM_STEP_NUM_TASKS", "1"}, {"SLURM_PROCID", "0"}});
    EXPECT_EQ(DetectMpiLaunch().unmanaged_tasks, 0u);
  }
  {
    LaunchEnvironment env({{"OMPI_COMM_WORLD_RANK", "x"}});
    EXPECT_FALSE(DetectMpiLaunch().launched);
  }
}

}  // namespace
}  // namespace xmpvo
