// SPDX-License-Identifier: Apache-2.0
// The `xmpvo sort` contract: --json keys, --out order files (input indices, degenerate
// cells left out), exit statuses 2 (bad arguments) and 3 (--audit found violations).
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_paths.h"

namespace xmpvo {
namespace {

using test::CmdResult;
using test::Xmpvo;

TEST(SortCli, JsonHasTheContractKeys) {
  const CmdResult r = Xmpvo("sort builtin:cheese,cells=3000 --eye 30.3,27.1,35.7 --json");
  ASSERT_EQ(r.status, 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);  // one object, nothing else on stdout
  for (const char* key :
       {"method", "cells", "ordered", "preprocess_ms", "sort_ms", "mpvo_arcs", "boundary_arcs",
        "facet_pairs_tested", "exact_fallbacks", "cycles", "cycle_cells"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["method"], "xmpvo");
  EXPECT_GT(j["cells"].get<uint64_t>(), 2000u);
  EXPECT_EQ(j["ordered"], j["cells"]);
  EXPECT_GT(j["mpvo_arcs"].get<uint64_t>(), 0u);
  EXPECT_GT(j["boundary_arcs"].get<uint64_t>(), 0u);  // cheese has cavities
  EXPECT_EQ(j["cycles"], 0);
  EXPECT_EQ(j["cycle_cells"], 0);
}

TEST(SortCli, EveryMethodOrdersEveryCell) {
  for (const char* method : {"centroid", "mpvo", "mpvonc", "xmpvo", "brute"}) {
    const CmdResult r =
        Xmpvo(std::string("sort builtin:cheese,cells=3000 --eye 30.3,27.1,35.7 --json --method ") +
              method);
    ASSERT_EQ(r.status, 0) << method;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["method"], method);
    EXPECT_EQ(j["ordered"], j["cells"]) << method;
  }
  const CmdResult adaptive =
      Xmpvo("sort builtin:cheese,cells=3000 --eye 30.3,27.1,35.7 --json --grid adaptive");
  ASSERT_EQ(adaptive.status, 0);
  EXPECT_EQ(nlohmann::json::parse(adaptive.out)["grid"], "adaptive");
}

TEST(SortCli, OutWritesInputIndicesWithoutDegenerateCells) {
  const std::string out = testing::TempDir() + "/xmpvo_sort_cli_spx.order";
  const CmdResult r =
      Xmpvo("sort " + test::SharedMesh("spx.inp") + " --eye 30,20,10 --json --out " + out);
  ASSERT_EQ(r.status, 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const uint64_t cells = j["cells"].get<uint64_t>(),
                 degenerate = j["degenerate_cells"].get<uint64_t>();
  EXPECT_EQ(degenerate, 1u);  // spx.inp's cell 0 repeats a vertex
  std::ifstream f(out);
  ASSERT_TRUE(f.good()) << out;
  std::string line;
  std::set<uint64_t> seen;
  uint64_t lines = 0;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    uint64_t index;
    std::string rest;
    ASSERT_TRUE(bool(s >> index)) << "not an index: '" << line << "'";
    EXPECT_FALSE(bool(s >> rest)) << "one index per line: '" << line << "'";
    EXPECT_LT(index, cells + degenerate);
    EXPECT_TRUE(seen.insert(index).second) << index << " listed twice";
    ++lines;
  }
  EXPECT_EQ(lines, cells);
  EXPECT_EQ(seen.count(0), 0u) << "the degenerate input cell 0 must be left out";
  // All the others are there: 1 .. input_cells - 1.
  EXPECT_EQ(seen.size(), cells);
  if (!seen.empty()) {
    EXPECT_EQ(*seen.begin(), 1u);
    EXPECT_EQ(*seen.rbegin(), cells + degenerate - 1);
  }
}

TEST(SortCli, BadArgumentsExitWithTwo) {
  const std::string mesh = "sort builtin:cheese,cells=3000 ";
  EXPECT_EQ(Xmpvo(mesh + "--eye 30,27,35 --method bogus").status, 2);
  EXPECT_EQ(Xmpvo(mesh + "--eye 30,27,35 --grid 0").status, 2);
  EXPECT_EQ(Xmpvo(mesh + "--eye 30,27,35 --grid lots").status, 2);
  EXPECT_EQ(Xmpvo(mesh + "--eye 1,2").status, 2);
  EXPECT_EQ(Xmpvo(mesh + "--target 1,2,3").status, 2);            // --target needs --eye
  EXPECT_EQ(Xmpvo(mesh + "--eye 30,27,35 --view +x").status, 2);  // --view frames: no --eye
  EXPECT_EQ(Xmpvo(mesh + "--view sideways").status, 2);
  EXPECT_EQ(Xmpvo(mesh + "--zoom 0").status, 2);
  EXPECT_EQ(Xmpvo(mesh + "--up 0,1,0").status, 2);  // --up needs --eye and --target
  EXPECT_EQ(Xmpvo("sort --eye 1,2,3").status, 2);  // no mesh
  EXPECT_EQ(Xmpvo("sort /nonexistent/mesh.vtk --eye 1,2,3").status, 2);
}

TEST(SortCli, WithoutAnEyeTheCameraFramesTheMesh) {
  // -z looks down from above the centre of the box.
  const CmdResult r = Xmpvo("sort builtin:cheese,cells=3000 --view -z --zoom 2 --json");
  ASSERT_EQ(r.status, 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const std::array<double, 3> eye = j["eye"].get<std::array<double, 3>>();
  const CmdResult plain = Xmpvo("sort builtin:cheese,cells=3000 --view -z --json");
  ASSERT_EQ(plain.status, 0);
  const std::array<double, 3> far = nlohmann::json::parse(plain.out)["eye"];
  EXPECT_DOUBLE_EQ(eye[0], far[0]);  // straight above the centre
  EXPECT_DOUBLE_EQ(eye[1], far[1]);
  EXPECT_GT(eye[2], 0);
  EXPECT_GT(far[2], eye[2]);  // zoom 2 is closer
  EXPECT_GT(j["ordered"].get<uint64_t>(), 0u);
}

TEST(SortCli, HelpExitsWithZero) {
  const CmdResult r = Xmpvo("sort --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("--method"), std::string::npos);
  EXPECT_NE(r.out.find("--audit"), std::string::npos);
}

TEST(SortCli, AuditExitsWithThreeOnViolations) {
  // From inside the cheese nearly every ray crosses many cells: centroid order is caught.
  const std::string view =
      "sort builtin:cheese,cells=3000 --eye 5.1,4.3,4.7 --audit --rays 20000 --json";
  const CmdResult centroid = Xmpvo(view + " --method centroid");
  EXPECT_EQ(centroid.status, 3);
  const nlohmann::json jc = nlohmann::json::parse(centroid.out);
  EXPECT_GT(jc["audit"]["violating_rays"].get<uint64_t>(), 0u);
  const CmdResult exact = Xmpvo(view + " --method xmpvo");
  EXPECT_EQ(exact.status, 0);
  const nlohmann::json jx = nlohmann::json::parse(exact.out);
  EXPECT_EQ(jx["audit"]["violating_rays"], 0);
  EXPECT_GT(jx["audit"]["rays_hit"].get<uint64_t>(), 0u);
}

}  // namespace
}  // namespace xmpvo
