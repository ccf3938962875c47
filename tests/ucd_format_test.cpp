// SPDX-License-Identifier: Apache-2.0
#include "engine/io/ucd_format.h"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "engine/mesh/raw_mesh.h"
#include "reader_test_util.h"

namespace xmpvo {
namespace {

// 6 nodes with arbitrary ids, 2 tets among other cells, two scalars and a vector.
const char kUcd[] = R"(# AVS UCD test file
  # an indented comment
6 8 5 1 0
10 0 0 0
20 1 0 0
30 0 1 0
40 0 0 1
50 1 1 1
7 2.5e0 2 2
1 1 tet 10 20 30 40
2 1 tri 10 20 30
3 2 hex 10 20 30 40 50 7 10 20
4 1 TET 20 30 40 50
5 3 line 10 7
6 3 pt 7
7 4 prism 10 20 30 40 50 7
8 4 pyr 10 20 30 40 50
3 1 3 1
density, g/cc
velocity, m/s
pressure,
10 1.5 0 0 0 100
20 2.5 0 0 0 200
30 3.5 0 0 0 300
40 4.5 0 0 0 400
50 5.5 0 0 0 500
7 6.5 1 2 3 600
1 1
material, none
1 11
2 12
3 13
4 14
5 15
6 16
8 18
7 17
)";

TEST(UcdReal, Spx) {
  std::string bytes = test::ReadShared("spx.inp");
  Result<RawMesh> r = ParseUcd(bytes, "spx.inp");
  ASSERT_TRUE(r.ok()) << r.message();
  test::ExpectConsistent(r.value());
  EXPECT_EQ(r->num_vertices(), 2896u);
  EXPECT_EQ(r->num_tets(), 12936u);
  ASSERT_EQ(r->fields.size(), 1u);
  EXPECT_EQ(r->fields[0].name, "density");
  EXPECT_EQ(r->fields[0].values[0], 0.2f);
  EXPECT_EQ(r->fields[0].values[2895], 1.0f);
  // The first cell "1 1 tet 1 1 2 21" repeats a vertex: kept, for FinishMesh to classify.
  EXPECT_EQ((std::vector<uint32_t>(r->tets.begin(), r->tets.begin() + 4)),
            (std::vector<uint32_t>{0, 0, 1, 20}));
  Result<TetMesh> mesh = FinishMesh(std::move(r).value());
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  EXPECT_EQ(mesh->input_cells, 12936u);
  ASSERT_FALSE(mesh->degenerate_cells.empty());
  EXPECT_EQ(mesh->degenerate_cells[0].input_index, 0u);
}

TEST(Ucd, HandMade) {
  Result<RawMesh> r = ParseUcd(kUcd, "hand.inp");
  ASSERT_TRUE(r.ok()) << r.message();
  test::ExpectConsistent(r.value());
  EXPECT_EQ(r->num_vertices(), 6u);
  EXPECT_EQ(test::TetCorners(r.value()), (std::vector<uint32_t>{0, 1, 2, 3, 1, 2, 3, 4}));
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kHex), 1u);
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kWedge), 1u);
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kPyramid), 1u);
  EXPECT_EQ(r->ignored_elements, 3u);  // tri, line, pt
  EXPECT_EQ(r->positions[15], 2.5);
  ASSERT_EQ(r->fields.size(), 2u);
  EXPECT_EQ(r->fields[0].name, "density");
  EXPECT_EQ(r->fields[0].values, (std::vector<float>{1.5f, 2.5f, 3.5f, 4.5f, 5.5f, 6.5f}));
  EXPECT_EQ(r->fields[1].name, "pressure");
  EXPECT_EQ(r->fields[1].values[5], 600.0f);
  EXPECT_TRUE(test::HasNote(r.value(), "'velocity'"));
  // Cell data by cell id (in any order), kept for the volume cells only, in file order.
  ASSERT_EQ(r->cell_fields.size(), 1u);
  EXPECT_EQ(r->cell_fields[0].name, "material");
  EXPECT_EQ(r->cell_fields[0].values, (std::vector<float>{11, 13, 14, 17, 18}));
}

TEST(Ucd, CellDataErrors) {
  const std::string good = kUcd;
  // A cell id the cell list does not define.
  Result<RawMesh> r = ParseUcd(test::Replace(good, "8 18\n", "9 18\n"), "bad.inp");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("cell data names cell id 9"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("bad.inp:"), std::string::npos) << r.message();
  // Truncated: the last cell's value is missing.
  r = ParseUcd(good.substr(0, good.rfind("7 17")), "short.inp");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("short.inp"), std::string::npos) << r.message();
  // Two cells with one id: the cell data could not say which it means.
  r = ParseUcd(test::Replace(good, "8 4 pyr", "7 4 pyr"), "twice.inp");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("cell id 7 is defined twice"), std::string::npos) << r.message();
}

TEST(Ucd, NoDataAndCrLf) {
  std::string text = "3 1 0 0 0\r\n1 0 0 0\r\n2 1 0 0\r\n3 0 1 0\r\n1 0 tri 1 2 3\r\n";
  Result<RawMesh> r = ParseUcd(text, "tri.inp");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->num_vertices(), 3u);
  EXPECT_EQ(r->num_tets(), 0u);
  EXPECT_EQ(r->ignored_elements, 1u);
  EXPECT_TRUE(r->fields.empty());
}

TEST(UcdErrors, NameTheFileAndLine) {
  struct Case {
    std::string from, to, expect;
  };
  const Case cases[] = {
      {"4 1 TET 20 30 40 50", "4 1 TET 20 30 40 55", "node id 55"},
      {"2 1 tri 10 20 30", "2 1 tri2 10 20 30", "unknown cell type 'tri2'"},
      {"30 0 1 0", "30 0 nan 0", "not finite"},
      {"40 0 0 1", "20 0 0 1", "node id 20 is defined twice"},
      {"3 1 3 1", "3 1 3 2", "add up to 6"},
      {"50 5.5 0 0 0 500", "51 5.5 0 0 0 500", "node id 51"},
      {"20 1 0 0", "20 1 0 x", "expected z coordinate"},
  };
  for (const Case& c : cases) {
    std::string text = kUcd;
    size_t at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, c.from.size(), c.to);
    Result<RawMesh> r = ParseUcd(text, "bad.inp");
    ASSERT_FALSE(r.ok()) << c.to;
    EXPECT_EQ(r.message().rfind("bad.inp:" + std::to_string(test::LineOf(text, c.to)) + ":", 0), 0u)
        << r.message();
    EXPECT_NE(r.message().find(c.expect), std::string::npos) << r.message();
  }
}

TEST(UcdErrors, TruncatedEmptyBinaryAndHugeCounts) {
  std::string text = kUcd;
  struct Case {
    std::string bytes, expect;
  };
  const Case cases[] = {
      {text.substr(0, text.find("3 2 hex")), "truncated"},
      {text.substr(0, text.find("30 3.5")), "truncated"},
      {"# only a comment\n", "empty"},
      {std::string("\x07\0\0\0binary", 10), "binary"},
      {"999999999 1 0 0 0\n1 0 0 0\n", "more than the rest"},
      {"1 1 99999999999 0 0\n1 0 0 0\n1 1 pt 1\n1 1\nx,\n1 1\n", "more than the rest"},
  };
  for (const Case& c : cases)
    EXPECT_TRUE(test::FailsWith(ParseUcd(c.bytes, "bad.inp"), "bad.inp", c.expect));
}

// Half the cuts and garbles in the first 2 KB.
const test::FuzzStyle kUcdFuzz = {.noise = test::AllChars("0123456789-+.eE#,\n \0\xff")};

TEST(UcdFuzz, TruncatedAndGarbled) {
  test::FuzzReader(kUcd, "hand.inp", 200, 200, 11, kUcdFuzz, ParseUcd);
  test::FuzzReader(test::ReadShared("spx.inp"), "spx.inp", 200, 200, 12, kUcdFuzz, ParseUcd);
}

}  // namespace
}  // namespace xmpvo
