// SPDX-License-Identifier: Apache-2.0
#include "engine/io/plot3d_format.h"

#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cstring>
#include <string>
#include <vector>

#include <fstream>

#include <nlohmann/json.hpp>

#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "reader_test_util.h"
#include "test_folder.h"
#include "test_paths.h"

namespace xmpvo {
namespace {

struct Layout {
  bool big, dbl, records, iblank, multi;
};

using Dims = std::array<int, 3>;

// Writes PLOT3D files the way Fortran writers do, in any layout.
class Writer {
 public:
  explicit Writer(const Layout& l) : l_(l) {}
  template <class T>
  void Put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (l_.big != (std::endian::native == std::endian::big))
      for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    out_.append(b, sizeof(T));
  }
  void Int(int32_t v) { Put(v); }
  void Real(double v) { l_.dbl ? Put(v) : Put(static_cast<float>(v)); }
  void Marker(uint64_t bytes) {
    if (l_.records) Int(static_cast<int32_t>(bytes));
  }
  // The block count (multi-block) and the dimensions, as grid and solution begin.
  void Header(const Layout& l, const std::vector<Dims>& blocks) {
    if (l.multi) Marker(4), Int(static_cast<int32_t>(blocks.size())), Marker(4);
    Marker(12 * blocks.size());
    for (const Dims& d : blocks)
      for (int n : d) Int(n);
    Marker(12 * blocks.size());
  }
  std::string& bytes() { return out_; }

 private:
  Layout l_;
  std::string out_;
};

// A grid of blocks, block b shifted by 10*b in x; point (i,j,k) of block b at
// (i + 10b, j + 0.1 i, k) and the iblank 0 at the points listed in `blanked`.
std::string Grid(const Layout& l, const std::vector<Dims>& blocks,
                 const std::vector<int>& blanked = {}) {
  Writer w(l);
  w.Header(l, blocks);
  for (size_t b = 0; b < blocks.size(); ++b) {
    const Dims& d = blocks[b];
    const int n = d[0] * d[1] * d[2];
    const uint64_t bytes = uint64_t(n) * (3 * (l.dbl ? 8 : 4) + (l.iblank ? 4 : 0));
    w.Marker(bytes);
    for (int axis = 0; axis < 3; ++axis)
      for (int p = 0; p < n; ++p) {
        const int i = p % d[0], j = p / d[0] % d[1], k = p / (d[0] * d[1]);
        w.Real(axis == 0 ? i + 10.0 * static_cast<double>(b) : axis == 1 ? j + 0.1 * i : k);
      }
    if (l.iblank)
      for (int p = 0; p < n; ++p)
        w.Int(std::find(blanked.begin(), blanked.end(), p) != blanked.end() ? 0 : (p % 2 ? 2 : 1));
    w.Marker(bytes);
  }
  return w.bytes();
}

// Its solution: density 1 + p, momentum (3, 4, 0) * density, energy 10 + p.
std::string Solution(const Layout& l, const std::vector<Dims>& blocks) {
  Writer w(l);
  w.Header(l, blocks);
  const int real = l.dbl ? 8 : 4;
  for (const Dims& d : blocks) {
    const int n = d[0] * d[1] * d[2];
    w.Marker(4 * real);
    for (double v : {0.5, 2.0, 1e6, 0.0}) w.Real(v);
    w.Marker(4 * real);
    w.Marker(uint64_t(5) * n * real);
    for (int q = 0; q < 5; ++q)
      for (int p = 0; p < n; ++p) {
        const double rho = 1 + p;
        w.Real(q == 0 ? rho : q == 1 ? 3 * rho : q == 2 ? 4 * rho : q == 3 ? 0 : 10 + p);
      }
    w.Marker(uint64_t(5) * n * real);
  }
  return w.bytes();
}

std::vector<Layout> AllLayouts() {
  std::vector<Layout> out;
  for (int m = 0; m < 32; ++m)
    out.push_back({(m & 1) != 0, (m & 2) != 0, (m & 4) != 0, (m & 8) != 0, (m & 16) != 0});
  return out;
}

TEST(Plot3dFormat, DetectsEveryLayout) {
  const std::vector<Dims> one = {{3, 4, 2}}, two = {{3, 4, 2}, {2, 2, 3}};
  for (const Layout& l : AllLayouts()) {
    const std::vector<Dims>& blocks = l.multi ? two : one;
    const std::string grid = Grid(l, blocks), q = Solution(l, blocks);
    Result<RawMesh> r = ParsePlot3d(grid, "g.xyz", q, "g.q", Plot3dOptions{});
    ASSERT_TRUE(r.ok()) << r.message();
    test::ExpectConsistent(r.value());
    const uint64_t points = l.multi ? 24 + 12 : 24, hexes = l.multi ? 6 + 2 : 6;
    EXPECT_EQ(r->num_vertices(), points);
    EXPECT_EQ(r->num_tets(), 5 * hexes);
    ASSERT_EQ(r->tet_cell.size(), 5 * hexes);
    EXPECT_EQ(r->tet_cell.back(), hexes - 1);
    // Point 5 of block 0 is (i=2, j=1, k=0).
    EXPECT_DOUBLE_EQ(r->positions[3 * 5], 2.0);
    EXPECT_NEAR(r->positions[3 * 5 + 1], 1.2, 1e-6);
    ASSERT_EQ(r->fields.size(), 4u);
    EXPECT_EQ(r->fields[0].name, "density");
    EXPECT_FLOAT_EQ(r->fields[0].values[5], 6.0f);
    EXPECT_EQ(r->fields[1].name, "momentum_magnitude");
    EXPECT_FLOAT_EQ(r->fields[1].values[5], 30.0f);
    EXPECT_EQ(r->fields[2].name, "energy");
    EXPECT_FLOAT_EQ(r->fields[2].values[5], 15.0f);
    // (1.4 - 1) (15 - 900 / 12)
    EXPECT_EQ(r->fields[3].name, "pressure");
    EXPECT_NEAR(r->fields[3].values[5], 0.4 * (15 - 900.0 / 12), 1e-4);
    EXPECT_TRUE(test::HasNote(r.value(), l.big ? "big-endian" : "little-endian"));
    EXPECT_TRUE(test::HasNote(r.value(), l.dbl ? "double precision" : "single precision"));
  }
}

TEST(Plot3dFormat, BlankedPointsLeaveTheirCellsOut) {
  const Layout l{true, false, false, true, false};
  // Point 0 touches one hexahedron, point 5 (2,1,0) touches two of the 2x3x1.
  Result<RawMesh> r = ParsePlot3d(Grid(l, {{3, 4, 2}}, {0, 5}), "g.xyz", "", "", {});
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->num_tets(), 5u * 3);
  EXPECT_TRUE(test::HasNote(r.value(), "left out 3 hexahedra"));
  // Cells keep their grid numbers: hexahedra 0, 1 and 3 are gone.
  EXPECT_EQ(r->tet_cell.front(), 2u);
}

TEST(Plot3dFormat, ForcedSettingsAndSixTetSplit) {
  const Layout l{false, true, true, false, false};
  const std::string grid = Grid(l, {{3, 3, 3}});
  Plot3dOptions o;
  ASSERT_TRUE(SetPlot3dOption("endian", "little", o).ok());
  ASSERT_TRUE(SetPlot3dOption("precision", "double", o).ok());
  ASSERT_TRUE(SetPlot3dOption("split", "6", o).ok());
  Result<RawMesh> r = ParsePlot3d(grid, "g.xyz", "", "", o);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->num_tets(), 6u * 8);
  Result<TetMesh> mesh = FinishMesh(std::move(r).value());
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  Result<Topology> topo = BuildTopology(mesh.value());
  ASSERT_TRUE(topo.ok());
  EXPECT_EQ(topo->num_boundary_facets(), 6u * 4 * 2);

  // Forcing the wrong precision finds no layout, and says what the header gave.
  ASSERT_TRUE(SetPlot3dOption("precision", "single", o).ok());
  EXPECT_TRUE(test::FailsWith(ParsePlot3d(grid, "g.xyz", "", "", o),
                              "g.xyz: byte 0: ", "points, which need"));
  EXPECT_FALSE(SetPlot3dOption("endian", "middle", o).ok());
  EXPECT_FALSE(SetPlot3dOption("colour", "red", o).ok());
  EXPECT_FALSE(SetPlot3dOption("gamma", "0.5", o).ok());
}

TEST(Plot3dFormat, BadInputNamesFileAndByte) {
  const Layout l{true, false, false, true, false};
  const std::vector<Dims> blocks = {{2, 2, 2}};
  // An IBlank of 3: the IBlanks start after 12 header bytes and 8 points x 3 floats.
  std::string grid = Grid(l, blocks);
  grid[12 + 96 + 4 * 3 + 3] = 3;
  EXPECT_TRUE(
      test::FailsWith(ParsePlot3d(grid, "g.xyz", "", "", {}), "g.xyz: byte 120: ", "IBlank 3"));
  // A header that contradicts the size.
  grid = Grid(l, blocks);
  grid.resize(grid.size() - 4);
  EXPECT_TRUE(test::FailsWith(ParsePlot3d(grid, "g.xyz", "", "", {}),
                              "g.xyz: byte 0: ", "but the file has"));
  // A truncated solution.
  grid = Grid(l, blocks);
  std::string q = Solution(l, blocks);
  q.resize(q.size() - 10);
  EXPECT_TRUE(
      test::FailsWith(ParsePlot3d(grid, "g.xyz", q, "g.q", {}), "g.q: byte 28: ", "truncated"));
  // A solution of another grid.
  q = Solution(l, {{2, 3, 2}});
  EXPECT_TRUE(test::FailsWith(ParsePlot3d(grid, "g.xyz", q, "g.q", {}),
                              "g.q: byte 0: ", "2 x 3 x 2 points but the grid's has 2 x 2 x 2"));
}

TEST(Plot3dFormat, FuzzedFilesFailCleanly) {
  const Layout l{false, false, true, true, true};
  const std::vector<Dims> blocks = {{3, 3, 2}, {2, 2, 2}};
  const std::string grid = Grid(l, blocks), q = Solution(l, blocks);
  test::FuzzStyle style;
  style.noise = test::AllChars("\0\1\2\3\4\x0c\xff");
  style.cut_head = 64;
  style.garble_head = 64;
  style.prefixes = {"g.q", "g.xyz"};
  test::FuzzReader(
      grid, "g.xyz", 200, 300, 16, style,
      [&](std::string_view v, const std::string& n) { return ParsePlot3d(v, n, q, "g.q", {}); });
  test::FuzzReader(q, "g.q", 200, 300, 17, style, [&](std::string_view v, const std::string&) {
    return ParsePlot3d(grid, "g.xyz", v, "g.q", {});
  });
}

TEST(Plot3dFormat, SolutionFoundBesideTheGrid) {
  EXPECT_EQ(Plot3dSolutionBeside(test::SharedMesh("bluntfinxyz.bin")),
            test::SharedMesh("bluntfinq.bin"));
  EXPECT_TRUE(IsPlot3dGridName("a/b.xyz"));
  EXPECT_TRUE(IsPlot3dGridName("b.BIN"));
  EXPECT_FALSE(IsPlot3dGridName("b.vtk"));
}

// The paper's Blunt Fin: 40 x 32 x 32 points, 5 tets per hexahedron.
TEST(Plot3dFormat, BluntFinFromItsFiles) {
  Result<TetMesh> mesh = LoadMesh(test::SharedMesh("bluntfinxyz.bin"));
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  EXPECT_EQ(mesh->num_vertices(), 40960u);
  EXPECT_EQ(mesh->input_cells, 187395u);
  EXPECT_EQ(mesh->num_tets() + mesh->degenerate_cells.size(), 187395u);
  ASSERT_EQ(mesh->input_cell_types.size(), 1u);
  EXPECT_EQ(mesh->input_cell_types[0].second, 37479u);
  ASSERT_NE(mesh->field("density"), nullptr);
  ASSERT_NE(mesh->field("pressure"), nullptr);
  // An unknown option is refused before anything is read.
  Result<TetMesh> bad = LoadMesh(test::SharedMesh("bluntfinxyz.bin") + ",endian=sideways");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("endian=big or little"), std::string::npos) << bad.message();
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string Flags(const Layout& l) {
  return std::string(",endian=") + (l.big ? "big" : "little") +
         ",precision=" + (l.dbl ? "double" : "single") + ",records=" + (l.records ? "yes" : "no") +
         ",iblank=" + (l.iblank ? "yes" : "no") + ",blocks=" + (l.multi ? "multi" : "single");
}

// Every layout setting from the command line: detected, and forced (each one on its own and
// all together), for all 32 layouts; a setting forced wrong is exit 2 naming the file; a
// relative q= is taken from the working directory.
TEST(Plot3dCli, EveryLayoutDetectedAndForced) {
  const std::string dir = test::Folder("plot3d_cli_layouts");
  const std::vector<Dims> blocks = {{3, 4, 2}, {2, 2, 3}};
  int index = 0;
  for (const Layout& l : AllLayouts()) {
    const std::vector<Dims> b = l.multi ? blocks : std::vector<Dims>{blocks[0]};
    std::string name = "g";
    name += std::to_string(index++);
    const std::vector<int> blank = l.iblank ? std::vector<int>{0} : std::vector<int>{};
    WriteFile(dir + "/" + name + ".xyz", Grid(l, b, blank));
    WriteFile(dir + "/" + name + ".q", Solution(l, b));
    // Point 0 of each block is blanked (with IBlank): one hexahedron of each left out.
    const uint64_t hexes = l.multi ? 6 + 2 : 6, blanked = l.iblank ? b.size() : 0;
    const std::string forced = Flags(l);
    // Detected; all forced; one setting forced at a time.
    std::vector<std::string> specs = {"", forced};
    for (size_t at = forced.find(','); at != std::string::npos;) {
      const size_t next = forced.find(',', at + 1);
      specs.push_back(forced.substr(at, next - at));
      at = next;
    }
    for (const std::string& opts : specs) {
      const test::CmdResult r =
          test::Xmpvo("info " + dir + "/" + name + ".xyz" + opts + " --json", true);
      ASSERT_EQ(r.status, 0) << name << opts << ": " << r.out;
      const nlohmann::json j = nlohmann::json::parse(r.out);
      EXPECT_EQ(j["input_volume_cells"].get<uint64_t>(), hexes - blanked) << name << opts;
      ASSERT_EQ(j["fields"].size(), 4u) << name << opts;  // the solution beside the grid
      EXPECT_EQ(j["fields"][0]["name"], "density");
      EXPECT_EQ(j["fields"][0]["data"], "point");
    }
    // Each setting forced to the other value: no layout fits, exit 2, the file named.
    for (const std::string& wrong :
         {std::string(",endian=") + (l.big ? "little" : "big"),
          std::string(",precision=") + (l.dbl ? "single" : "double"),
          std::string(",records=") + (l.records ? "no" : "yes"),
          std::string(",blocks=") + (l.multi ? "single" : "multi")}) {
      const test::CmdResult r = test::Xmpvo("info " + dir + "/" + name + ".xyz" + wrong, true);
      EXPECT_EQ(r.status, 2) << name << wrong << ": " << r.out;
      EXPECT_NE(r.out.find(name + ".xyz"), std::string::npos) << r.out;
    }
  }
  // A relative q= from the working directory; q=none; a missing q file; a bad option.
  WriteFile(dir + "/other.sol", Solution(AllLayouts()[0], {blocks[0]}));
  test::CmdResult r = test::Xmpvo("info " + dir + "/g0.xyz,q=other.sol --json", true);
  EXPECT_EQ(r.status, 2) << r.out;  // not in this working directory
  EXPECT_NE(r.out.find("q=other.sol: no such solution file"), std::string::npos) << r.out;
  r = test::Xmpvo("info g0.xyz,q=other.sol --json", true, "cd " + dir + " &&");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["fields"].size(), 4u);
  r = test::Xmpvo("info g0.xyz,q=none --json", true, "cd " + dir + " &&");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["fields"].size(), 0u);
  r = test::Xmpvo("info g0.xyz,q= --json", true, "cd " + dir + " &&");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("names no file"), std::string::npos) << r.out;
  r = test::Xmpvo("info g0.xyz,endian --json", true, "cd " + dir + " &&");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("'endian' is not key=value"), std::string::npos) << r.out;
  r = test::Xmpvo("info g0.xyz,iblank=maybe --json", true, "cd " + dir + " &&");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("use iblank=yes or no"), std::string::npos) << r.out;
  // IBlank forced on a file without it finds no layout.
  r = test::Xmpvo("info g0.xyz,iblank=yes", true, "cd " + dir + " &&");
  EXPECT_EQ(r.status, 2) << r.out;
  // Every option is in --help.
  r = test::Xmpvo("info --help");
  for (const char* o : {"q=FILE|none", "endian=big|little", "precision=single|double",
                        "records=yes|no", "iblank=yes|no", "blocks=single|multi", "split=5|6",
                        "gamma=G"})
    EXPECT_NE(r.out.find(o), std::string::npos) << o;
}

// In a job, q= is a path of the job like mesh.path: taken from the job file's folder, not
// from the working directory; a missing one is an error naming the key before any work.
TEST(Plot3dCli, JobTakesQFromTheJobFolder) {
  const std::string dir = test::Folder("plot3d_cli_job");
  const Layout l{true, false, false, false, false};
  std::filesystem::create_directories(dir + "/data");
  WriteFile(dir + "/data/grid.xyz", Grid(l, {{3, 3, 3}}));
  WriteFile(dir + "/data/flow.sol", Solution(l, {{3, 3, 3}}));
  auto job = [&](const std::string& mesh_path) {
    const std::string path = dir + "/job.json";
    WriteFile(path, R"({"mesh": {"path": ")" + mesh_path +
                        R"(", "field": "pressure"}, "camera": {"orbit": {"turns": 1}, "frames": 2},
                         "output": {"folder": "out"}})");
    return path;
  };
  test::CmdResult r = test::Xmpvo("run " + job("data/grid.xyz,q=data/flow.sol") + " --check", true,
                                  "cd / &&");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find(dir + "/data/flow.sol"), std::string::npos) << r.out;
  r = test::Xmpvo("run " + job("data/grid.xyz,q=flow.sol") + " --check", true, "cd / &&");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("mesh.path"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("q=" + dir + "/flow.sol: no such solution file"), std::string::npos)
      << r.out;
  r = test::Xmpvo("run " + job("data/grid.xyz,precision=quad") + " --check", true, "cd / &&");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("use precision=single or double"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace xmpvo
