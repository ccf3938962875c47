// SPDX-License-Identifier: Apache-2.0
// The command-line contract: subcommands, --help, --json output and exit statuses.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_paths.h"

namespace xmpvo {
namespace {

using test::CmdResult;
using test::Xmpvo;

TEST(Cli, HelpListsEveryCommand) {
  CmdResult r = Xmpvo("--help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("info"), std::string::npos);
  EXPECT_NE(r.out.find("convert"), std::string::npos);
  EXPECT_NE(r.out.find("--threads"), std::string::npos);
}

TEST(Cli, CommandHelpDescribesOptions) {
  CmdResult r = Xmpvo("info --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("--json"), std::string::npos);
  EXPECT_NE(r.out.find("--threads N"), std::string::npos);
  EXPECT_NE(r.out.find("cheese"), std::string::npos);  // the scene list
}

TEST(Cli, BadArgumentsExitWithTwo) {
  EXPECT_EQ(Xmpvo("").status, 2);
  EXPECT_EQ(Xmpvo("frobnicate").status, 2);
  EXPECT_EQ(Xmpvo("info").status, 2);
  EXPECT_EQ(Xmpvo("info builtin:box --bogus").status, 2);
  EXPECT_EQ(Xmpvo("info builtin:box --threads -1").status, 2);
  EXPECT_EQ(Xmpvo("info builtin:box --threads").status, 2);
  CmdResult missing = Xmpvo("info /nonexistent/mesh.vtk", true);
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.out.find("/nonexistent/mesh.vtk"), std::string::npos);
  CmdResult format = Xmpvo("info " + std::string(XMPVO_SOURCE_DIR) + "/CMakeLists.txt", true);
  EXPECT_EQ(format.status, 2);
  EXPECT_NE(format.out.find("unknown mesh format"), std::string::npos);
}

TEST(Cli, InfoJsonIsOneObjectWithTheContractKeys) {
  CmdResult r = Xmpvo("info builtin:box,cells=6000 --json --threads 1");
  ASSERT_EQ(r.status, 0);
  nlohmann::json j = nlohmann::json::parse(r.out);  // throws (fails) on anything but one object
  for (const char* key :
       {"vertices", "cells", "degenerate_cells", "reoriented_cells", "boundary_facets",
        "hull_facets", "components", "bbox", "fields", "read_ms", "topology_ms"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_GT(j["cells"].get<int>(), 4000);
  EXPECT_EQ(j["components"].get<int>(), 1);
  EXPECT_EQ(j["boundary_facets"], j["hull_facets"]);  // a box is convex
  EXPECT_EQ(j["bbox"].size(), 2u);
  EXPECT_EQ(j["bbox"][0].size(), 3u);
}

TEST(Cli, InfoTextOnARealMesh) {
  CmdResult r = Xmpvo("info " + test::SharedMesh("spx.inp"));
  ASSERT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("degenerate cells"), std::string::npos);
  EXPECT_NE(r.out.find("input cell 0: repeated vertex"), std::string::npos);
}

TEST(Cli, ConvertWritesAMeshThatReadsBack) {
  const std::string out = testing::TempDir() + "/xmpvo_cli_convert.vtk";
  ASSERT_EQ(Xmpvo("convert builtin:cheese,cells=3000 --out " + out).status, 0);
  CmdResult a = Xmpvo("info builtin:cheese,cells=3000 --json"),
            b = Xmpvo("info " + out + " --json");
  ASSERT_EQ(b.status, 0);
  nlohmann::json ja = nlohmann::json::parse(a.out), jb = nlohmann::json::parse(b.out);
  for (const char* key : {"vertices", "cells", "boundary_facets", "hull_facets", "components"})
    EXPECT_EQ(ja[key], jb[key]) << key;
  EXPECT_EQ(Xmpvo("convert builtin:box --out /tmp/x.obj").status, 2);
  EXPECT_EQ(Xmpvo("convert builtin:box").status, 2);
}

// A mesh of prisms: info lists its input cells, convert writes its tets, and sort's order
// and --cells-out sidecar read back line by line.
TEST(Cli, PrismMeshInfoConvertAndCellsSidecar) {
  const std::string mesh = test::SharedMesh("PentaHexa.vtk");
  CmdResult info = Xmpvo("info " + mesh + " --json");
  ASSERT_EQ(info.status, 0);
  nlohmann::json j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j["input_cell_types"]["pentagonal prism"], 60);
  EXPECT_EQ(j["input_cell_types"]["hexagonal prism"], 150);
  EXPECT_EQ(j["input_volume_cells"], 210);
  EXPECT_EQ(j["tets_made"], j["input_cells"]);
  EXPECT_EQ(j["fields"][0]["data"], "point");

  const std::string vtk = testing::TempDir() + "/xmpvo_cli_pentahexa.vtk";
  ASSERT_EQ(Xmpvo("convert " + mesh + " --out " + vtk).status, 0);
  nlohmann::json k = nlohmann::json::parse(Xmpvo("info " + vtk + " --json").out);
  EXPECT_EQ(k["cells"], j["cells"]);
  EXPECT_EQ(k["boundary_facets"], j["boundary_facets"]);

  const std::string order = testing::TempDir() + "/xmpvo_cli_pentahexa.order",
                    cells = testing::TempDir() + "/xmpvo_cli_pentahexa.cells";
  ASSERT_EQ(Xmpvo("sort " + mesh + " --eye 3,2,1 --out " + order + " --cells-out " + cells).status,
            0);
  auto lines = [](const std::string& path) {
    std::vector<long> v;
    FILE* f = std::fopen(path.c_str(), "r");
    char buf[256];
    while (f && std::fgets(buf, sizeof buf, f))
      if (buf[0] != '#') v.push_back(std::strtol(buf, nullptr, 10));
    if (f) std::fclose(f);
    return v;
  };
  const std::vector<long> o = lines(order), c = lines(cells);
  ASSERT_EQ(o.size(), c.size());
  ASSERT_EQ(o.size(), j["cells"].get<size_t>());
  for (long cell : c) {
    EXPECT_GE(cell, 0);
    EXPECT_LT(cell, 210);
  }
}

TEST(Cli, BadPlot3dExitsWithTwoNamingTheFile) {
  const std::string grid = test::SharedMesh("bluntfinxyz.bin");
  CmdResult r = Xmpvo("info " + grid + ",precision=double", true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find(grid + ": byte 0:"), std::string::npos) << r.out;
  EXPECT_EQ(Xmpvo("info " + grid + ",q=/nonexistent.q", true).status, 2);
}

// Cell data through the CLI: info says which fields are point and which cell data; render
// draws a cell field constant per cell or averaged, equal to the reference; convert keeps
// it (per tet); bad values and meshes without cell data exit 2.
TEST(Cli, CellDataInfoRenderAndConvert) {
  const std::string mesh = test::SharedMesh("PentaHexa.vtk");
  nlohmann::json j = nlohmann::json::parse(Xmpvo("info " + mesh + " --json").out);
  ASSERT_EQ(j["fields"].size(), 2u);
  EXPECT_EQ(j["fields"][0]["name"], "scalar2");
  EXPECT_EQ(j["fields"][0]["data"], "point");
  EXPECT_EQ(j["fields"][1]["name"], "scalar1");
  EXPECT_EQ(j["fields"][1]["data"], "cell");
  CmdResult text = Xmpvo("info " + mesh);
  EXPECT_NE(text.out.find("scalar1 ["), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("], cell data"), std::string::npos) << text.out;

  EXPECT_NE(Xmpvo("render --help").out.find("--cell-data constant|average"), std::string::npos);
  const std::string out = testing::TempDir() + "/xmpvo_cli_cell_data.exr";
  for (const char* mode : {"constant", "average"}) {
    CmdResult r = Xmpvo("render " + mesh + " --field scalar1 --cell-data " + mode +
                        " --size 64x48 --out " + out + " --compare-reference --json");
    ASSERT_EQ(r.status, 0) << r.out;
    nlohmann::json k = nlohmann::json::parse(r.out);
    EXPECT_EQ(k["field"], "scalar1");
    EXPECT_EQ(k["field_data"], std::string("cell ") + mode);
    EXPECT_GT(k["covered_pixels"].get<uint64_t>(), 100u);
    EXPECT_LT(k["max_abs_error"].get<double>(), 2e-3) << mode;
  }
  // Without --cell-data the point field of the default comes first; --field finds the cell one.
  CmdResult r = Xmpvo("render " + mesh + " --size 32x24 --out " + out + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["field_data"], "point");
  r = Xmpvo("render " + mesh + " --field scalar1 --size 32x24 --out " + out + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["field_data"], "cell constant");

  r = Xmpvo("render " + mesh + " --cell-data mean --out " + out, true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--cell-data mean: expected constant"), std::string::npos) << r.out;
  r = Xmpvo("render builtin:box,cells=1000 --cell-data average --out " + out, true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--cell-data: builtin:box,cells=1000 has no cell data"), std::string::npos)
      << r.out;
  r = Xmpvo("render " + mesh + " --field scalar2 --cell-data constant --out " + out, true);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("'scalar2' is point data"), std::string::npos) << r.out;

  // convert writes the tets, each with its input cell's value.
  const std::string vtk = testing::TempDir() + "/xmpvo_cli_cell_data.vtk";
  ASSERT_EQ(Xmpvo("convert " + mesh + " --out " + vtk).status, 0);
  nlohmann::json c = nlohmann::json::parse(Xmpvo("info " + vtk + " --json").out);
  ASSERT_EQ(c["fields"].size(), 2u);
  EXPECT_EQ(c["fields"][1]["name"], "scalar1");
  EXPECT_EQ(c["fields"][1]["data"], "cell");
  EXPECT_EQ(c["fields"][1]["min"], j["fields"][1]["min"]);
  EXPECT_EQ(c["fields"][1]["max"], j["fields"][1]["max"]);

  // kiefer.vtu: its von Mises stress (cell data, no point data) is the default scalar.
  j = nlohmann::json::parse(Xmpvo("info " + test::SharedMesh("kiefer.vtu") + " --json").out);
  ASSERT_EQ(j["fields"].size(), 1u);
  EXPECT_EQ(j["fields"][0]["name"], "Equivalent (von-Mises) Stress (psi)");
  EXPECT_EQ(j["fields"][0]["data"], "cell");
  for (const auto& n : j["notes"])
    EXPECT_EQ(n.get<std::string>().find("CellData"), std::string::npos) << n;
}

}  // namespace
}  // namespace xmpvo
