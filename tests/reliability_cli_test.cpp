// SPDX-License-Identifier: Apache-2.0
// The README's "Reliability" promises through the command line, one test each: bad input
// exits 2 naming the file (never a CHECK, exit 134, or a hang), and a full disk never
// leaves a half-written file under a final name nor a success report.
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "small_disk.h"
#include "test_folder.h"
#include "test_paths.h"

namespace xmpvo {
namespace {

namespace fs = std::filesystem;
using test::CmdResult;
using test::Xmpvo;

void WriteText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// Two tets sharing a face, every coordinate times 2^e (or plus `offset`), as VTK legacy.
std::string TwoTetsVtk(int e, double offset = 0) {
  const double p[5][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  std::string s = "# vtk DataFile Version 4.2\ntwo tets\nASCII\nDATASET UNSTRUCTURED_GRID\n"
                  "POINTS 5 double\n";
  char buf[128];
  for (const auto& q : p) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g\n", std::ldexp(q[0], e) + offset,
                  std::ldexp(q[1], e) + offset, std::ldexp(q[2], e) + offset);
    s += buf;
  }
  return s + "CELLS 2 10\n4 0 1 2 3\n4 1 2 3 4\nCELL_TYPES 2\n10\n10\n";
}

TEST(Reliability, CoordinatesOutsideTheExactRangeExit2NamingFileAndVertex) {
  const std::string dir = test::Folder("rel_range");
  struct Case {
    std::string name;
    int e;
    double offset;
  };
  for (const Case& c : {Case{"up340", 340, 0}, Case{"down345", -345, 0}, Case{"off305", 0, 1e305}}) {
    const std::string file = dir + "/" + c.name + ".vtk";
    WriteText(file, TwoTetsVtk(c.e, c.offset));
    for (const std::string& cmd : {"info " + file, "sort " + file + " --eye 0.3,0.2,5",
                                   "render " + file + " --eye 0.3,0.2,5 --target 0,0,0 --out " + dir + "/x.exr"}) {
      const CmdResult r = Xmpvo(cmd + " --threads 1", true);
      EXPECT_EQ(r.status, 2) << cmd << ": " << r.out;  // not 134 (a CHECK)
      EXPECT_NE(r.out.find(file + ": vertex "), std::string::npos) << cmd << ": " << r.out;
      EXPECT_NE(r.out.find("exact predicates"), std::string::npos) << r.out;
    }
  }
  // Inside the range the same mesh sorts, with the same order as at unit scale.
  const std::string unit = dir + "/unit.vtk", big = dir + "/big.vtk";
  WriteText(unit, TwoTetsVtk(0));
  WriteText(big, TwoTetsVtk(240));
  const double eye = std::ldexp(0.3, 240), eye_z = std::ldexp(5.0, 240);
  char eye_arg[128];
  std::snprintf(eye_arg, sizeof eye_arg, "%.17g,%.17g,%.17g", eye, eye, eye_z);
  ASSERT_EQ(Xmpvo("sort " + unit + " --eye 0.3,0.3,5 --out " + dir + "/a.txt").status, 0);
  ASSERT_EQ(Xmpvo("sort " + big + " --eye " + eye_arg + " --out " + dir + "/b.txt").status, 0);
  auto order = [](const std::string& path) {  // the cell lines, not the '#' header
    std::ifstream in(path);
    std::string line, cells;
    while (std::getline(in, line))
      if (!line.empty() && line[0] != '#') cells += line + "\n";
    return cells;
  };
  EXPECT_FALSE(order(dir + "/a.txt").empty());
  EXPECT_EQ(order(dir + "/a.txt"), order(dir + "/b.txt"));
  // The audit's single-precision rays would see nothing at 2^240: refused, not a vacuous OK.
  const CmdResult audit =
      Xmpvo("audit " + big + " --eye " + eye_arg + " --order " + dir + "/b.txt", true);
  EXPECT_EQ(audit.status, 2) << audit.out;
  EXPECT_NE(audit.out.find("single-precision rays"), std::string::npos) << audit.out;
  const CmdResult eye_far = Xmpvo("sort " + unit + " --eye 1e300,0,0", true);
  EXPECT_EQ(eye_far.status, 2);
  EXPECT_NE(eye_far.out.find("--eye: x = 1e+300 exceeds 2^250"), std::string::npos) << eye_far.out;
  // A framed eye is checked too: a tiny --zoom put it at 1e200 (a silently overflowing sort,
  // and render's exit 1), a huge one onto the target (exit 1).
  for (const std::string& cmd : {"sort " + unit + " --zoom 1e-200",
                                 "render " + unit + " --zoom 1e-200 --size 16x16 --out " + dir + "/z.exr",
                                 "render " + unit + " --zoom 1e20 --size 16x16 --out " + dir + "/z.exr"}) {
    const CmdResult r = Xmpvo(cmd, true);
    EXPECT_EQ(r.status, 2) << cmd << ": " << r.out;
    EXPECT_NE(r.out.find("zoom 1e"), std::string::npos) << cmd << ": " << r.out;
    EXPECT_FALSE(fs::exists(dir + "/z.exr")) << cmd;
  }
}

TEST(Reliability, DevicesFifosAndNonImagesAreRefusedAtOnce) {
  const std::string dir = test::Folder("rel_devices");
  const std::string text_exr = dir + "/text.exr";
  WriteText(text_exr, "this is not an image\n");
  CmdResult r = Xmpvo("diff /dev/zero " + text_exr, true);  // spun forever before
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("/dev/zero: not a regular file"), std::string::npos) << r.out;
  r = Xmpvo("diff " + text_exr + " " + text_exr, true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find(text_exr + ": not an image"), std::string::npos) << r.out;
  // A mesh name that is a device (through a link) or a FIFO: refused, not read forever.
  fs::create_symlink("/dev/zero", dir + "/zero.vtk");
  ASSERT_EQ(::mkfifo((dir + "/pipe.msh").c_str(), 0600), 0);
  for (const char* name : {"/zero.vtk", "/pipe.msh"}) {
    r = Xmpvo("info " + dir + name, true);
    EXPECT_EQ(r.status, 2) << name << ": " << r.out;
    EXPECT_NE(r.out.find("not a regular file"), std::string::npos) << r.out;
  }
}

// The peak resident memory, in KiB, of the largest finished process this one waited for
// (the xmpvo runs through popen's shell).
long PeakChildKib() {
  struct rusage u {};
  ::getrusage(RUSAGE_CHILDREN, &u);
  return u.ru_maxrss;
}

// 3 GiB of zeros (sparse: no disk used) under every mesh extension: refused from the first
// bytes, with the reader's own first-line message, and never read whole (PLOT3D, which
// has no magic, once read all 3 GiB before its header check).
TEST(Reliability, AHugeFileOfZerosIsRefusedFromItsFirstBytes) {
  const std::string dir = test::Folder("rel_sparse");
  const long peak_before = PeakChildKib();
  const std::pair<const char*, const char*> cases[] = {
      {"z.vtk", "not a VTK legacy file"},  {"z.vtu", "not a VTK XML file"},
      {"z.msh", "not a Gmsh mesh"},        {"z.inp", "looks binary"},
      {"z.node", "not a TetGen file"},     {"z.bin", "not a whole 3-D binary PLOT3D grid"},
      {"z.xyz", "no layout gives a plausible header"}};
  for (const auto& [name, message] : cases) {
    const std::string path = dir + "/" + name;
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::ftruncate(fd, off_t(3) << 30), 0);
    ::close(fd);
    if (std::string(name) == "z.node") WriteText(dir + "/z.ele", "1 4 0\n0 0 1 2 3\n");
    const CmdResult r = Xmpvo("info " + path + " --threads 1", true);
    EXPECT_EQ(r.status, 2) << name << ": " << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << name << ": " << r.out;
    fs::remove(path);
  }
  constexpr long kGiB = 1 << 20;  // in KiB
  if (peak_before < kGiB) {  // else an earlier test in this process ran a big child
    EXPECT_LT(PeakChildKib(), kGiB) << "a 3 GiB file was read whole before it was refused";
  }
}

TEST(Reliability, SortOutOntoAFolderSaysWhy) {
  const std::string dir = test::Folder("rel_sort_out");
  const CmdResult r = Xmpvo("sort builtin:box,cells=1000 --eye 3,4,5 --out " + dir, true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("a folder has that name"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("Success"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::is_empty(dir));
  const CmdResult g = Xmpvo("sort builtin:box,cells=1000 --eye 3,4,5 --grid 0", true);
  EXPECT_EQ(g.status, 2) << g.out;
}

TEST(Reliability, SortJsonReportsThisSortsExactFallbacks) {
  const CmdResult r = Xmpvo("sort builtin:cheese,cells=3000 --eye 3,0,5 --json --threads 2");
  ASSERT_EQ(r.status, 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["exact_fallbacks"].get<uint64_t>(), 0u);  // integer eye on grid planes
}

TEST(Reliability, FullDiskRenderFailsAndLeavesNoFile) {
  test::SmallDisk disk("rel_full_render", 64);
  if (!disk.mounted()) GTEST_SKIP() << disk.why_not();
  const std::string out = disk.File("frame.exr");
  const CmdResult r = Xmpvo("render builtin:cheese,cells=3000 --eye 3.1,-4.2,2.5 --target 0,0,0 "
                            "--size 640x480 --float --threads 2 --out " + out, true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("No space left on device"), std::string::npos) << r.out;
  EXPECT_TRUE(disk.Entries().empty()) << disk.Entries().front();
}

// A job on a nearly full disk: every frame whose file does not fit is reported failed;
// every frame reported ok is a complete, readable image.
TEST(Reliability, FullDiskJobReportsFramesFailedAndEveryOkFrameIsReadable) {
  test::SmallDisk disk("rel_full_job", 1024);
  if (!disk.mounted()) GTEST_SKIP() << disk.why_not();
  const std::string dir = test::Folder("rel_full_job_spec");
  WriteText(dir + "/job.json", R"({"mesh": "builtin:cheese,cells=3000",
    "camera": {"frames": 12}, "render": {"size": [320, 240], "pixel_type": "float"},
    "output": {"folder": ")" + disk.path() + R"("}})");
  const CmdResult r = Xmpvo("run " + dir + "/job.json --threads 2", true);
  EXPECT_NE(r.status, 0) << r.out;
  int ok = 0, failed = 0;
  std::ifstream in(disk.File("manifest.json"));
  if (in) {
    const nlohmann::json m = nlohmann::json::parse(in);
    for (const auto& f : m["frames"]) {
      if (f["status"] == "ok") {
        ++ok;
        const CmdResult d = Xmpvo("diff " + disk.File(f["file"]) + " " + disk.File(f["file"]));
        EXPECT_EQ(d.status, 0) << f["file"];
      } else {
        ++failed;
        EXPECT_NE(f["reason"].get<std::string>().find("No space left"), std::string::npos);
        EXPECT_FALSE(fs::exists(disk.File(f["file"]))) << f["file"];
      }
    }
  }
  for (const std::string& name : disk.Entries())
    EXPECT_EQ(name.find(".tmp."), std::string::npos) << name;
  EXPECT_GT(failed, 0);
  EXPECT_GT(ok + failed, 0);
}

// No room even for the manifest: the summary said "manifest: PATH" and "reasons in the
// manifest" for a file that was never written.
TEST(Reliability, FullDiskJobWithoutRoomForTheManifestDoesNotClaimIt) {
  test::SmallDisk disk("rel_full_manifest", 4);  // one page: no frame, no manifest fits
  if (!disk.mounted()) GTEST_SKIP() << disk.why_not();
  const std::string dir = test::Folder("rel_full_manifest_spec");
  WriteText(dir + "/job.json", R"({"mesh": "builtin:cheese,cells=1000",
    "camera": {"frames": 48}, "render": {"size": [64, 48], "pixel_type": "float"},
    "output": {"folder": ")" + disk.path() + R"("}})");
  const CmdResult r = Xmpvo("run " + dir + "/job.json --threads 2", true);
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("cannot write the manifest"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("manifest: NOT written"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("reasons in the manifest"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(disk.File("manifest.json")));
  const CmdResult j = Xmpvo("run " + dir + "/job.json --threads 2 --json --quiet");
  EXPECT_EQ(j.status, 1) << j.out;
  const nlohmann::json out = nlohmann::json::parse(j.out, nullptr, false);
  ASSERT_TRUE(out.is_object()) << j.out;
  EXPECT_NE(out.value("manifest_error", "").find("No space left"), std::string::npos) << j.out;
  for (const std::string& name : disk.Entries())
    EXPECT_EQ(name.find(".tmp."), std::string::npos) << name;
}

}  // namespace
}  // namespace xmpvo
