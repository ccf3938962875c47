// SPDX-License-Identifier: Apache-2.0
#include "engine/io/gmsh_format.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "engine/mesh/raw_mesh.h"
#include "reader_test_util.h"

namespace xmpvo {
namespace {

// The count on the line after "$Nodes" (MSH 2.2).
uint64_t NodesHeaderCount(const std::string& bytes) {
  size_t at = bytes.find("$Nodes\n");
  if (at == std::string::npos) return 0;
  return std::stoull(bytes.substr(at + 7, 20));
}

// Binary file builder; the host is assumed little-endian (x86, ARM).
class Bin {
 public:
  explicit Bin(bool big_endian = false) : big_endian_(big_endian) {}
  Bin& Text(std::string_view s) {
    out_ += s;
    return *this;
  }
  template <class T>
  Bin& Put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big_endian_) std::reverse(b, b + sizeof(T));
    out_.append(b, sizeof(T));
    return *this;
  }
  Bin& I(int32_t v) { return Put(v); }
  Bin& S(uint64_t v) { return Put(v); }
  Bin& D(double v) { return Put(v); }
  const std::string& str() const { return out_; }

 private:
  bool big_endian_;
  std::string out_;
};

// The hand-made mesh of every format below: 9 nodes, 2 tets (in file order: (1,2,3,4),
// (2,3,4,5)), 3 triangles interleaved with them and one hexahedron.
constexpr double kCoords[9][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1},
                                  {1, 1, 0}, {1, 0, 1}, {0, 1, 1}, {2, 2, 2}};
const std::vector<uint32_t> kExpectedTets = {0, 1, 2, 3, 1, 2, 3, 4};

void ExpectHandMesh(const Result<RawMesh>& r) {
  ASSERT_TRUE(r.ok()) << r.message();
  test::ExpectConsistent(r.value());
  EXPECT_EQ(r->num_vertices(), 9u);
  EXPECT_EQ(test::TetCorners(r.value()), kExpectedTets);
  EXPECT_EQ(r->ignored_elements, 3u);
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kHex), 1u);
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kWedge) +
                test::CellCount(r.value(), CellShape::kPyramid) + r->other_volume_cells,
            0u);
  for (int v = 0; v < 9; ++v)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(r->positions[3 * v + k], kCoords[v][k]);
}

const char kAscii22[] = R"($MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
1
3 1 "the volume"
$EndPhysicalNames
$Nodes
9
1 0 0 0
2 1 0 0
3 0 1 0
4 0 0 1
5 1 1 1
6 1 1 0
7 1 0 1
8 0 1 1
9 2 2 2
$EndNodes
$Elements
6
1 2 2 0 1 1 2 3
2 2 2 0 1 1 2 4
3 4 2 1 1 1 2 3 4
4 2 2 0 1 1 3 4
5 5 2 1 1 1 2 6 3 4 7 5 8
6 4 2 1 1 2 3 4 5
$EndElements
)";

// Node tags for the 4.1 files: sparse, one beyond 32 bits.
const uint64_t kTags41[9] = {10, 20, 30, 40, 5000000000ull, 60, 70, 80, 90};

const char kAscii41[] = R"($MeshFormat
4.1 0 8
$EndMeshFormat
$Entities
0 0 1 1
1 0 0 0 1 1 1 0 0
1 0 0 0 2 2 2 1 5 1 1
$EndEntities
$Nodes
2 9 10 5000000000
2 1 1 4
10
20
30
40
0 0 0 0.5 0.5
1 0 0 0.5 0.5
0 1 0 0.5 0.5
0 0 1 0.5 0.5
3 1 0 5
5000000000
60
70
80
90
1 1 1
1 1 0
1 0 1
0 1 1
2 2 2
$EndNodes
$Elements
3 6 1 6
2 1 2 3
1 10 20 30
2 10 20 40
4 10 30 40
3 1 4 2
3 10 20 30 40
6 20 30 40 5000000000
3 1 5 1
5 10 20 60 30 40 70 5000000000 80
$EndElements
)";

std::string Binary22(bool big_endian) {
  Bin b(big_endian);
  b.Text("$MeshFormat\n2.2 1 8\n").I(1).Text("\n$EndMeshFormat\n$Nodes\n9\n");
  for (int v = 0; v < 9; ++v) b.I(v + 1).D(kCoords[v][0]).D(kCoords[v][1]).D(kCoords[v][2]);
  b.Text("\n$EndNodes\n$Elements\n6\n");
  b.I(2).I(2).I(2).I(1).I(0).I(1).I(1).I(2).I(3).I(2).I(0).I(1).I(1).I(2).I(4);  // 2 tris
  b.I(4).I(1).I(2).I(3).I(0).I(1).I(1).I(2).I(3).I(4);                           // tet
  b.I(2).I(1).I(2).I(4).I(0).I(1).I(1).I(3).I(4);                                // tri
  b.I(5).I(1).I(2).I(5).I(0).I(1);
  for (int v : {1, 2, 6, 3, 4, 7, 5, 8}) b.I(v);        // hex
  b.I(4).I(1).I(2).I(6).I(0).I(1).I(2).I(3).I(4).I(5);  // tet
  b.Text("\n$EndElements\n");
  return b.str();
}

std::string Binary41() {
  Bin b;
  b.Text("$MeshFormat\n4.1 1 8\n").I(1).Text("\n$EndMeshFormat\n");
  b.Text("$Entities\n").S(0).S(0).S(1).S(1);
  b.I(1).D(0).D(0).D(0).D(1).D(1).D(1).S(0).S(0);
  b.I(1).D(0).D(0).D(0).D(2).D(2).D(2).S(1).I(5).S(1).I(1);
  b.Text("\n$EndEntities\n$Nodes\n");
  b.S(2).S(9).S(10).S(kTags41[4]);
  b.I(2).I(1).I(1).S(4);
  for (int v = 0; v < 4; ++v) b.S(kTags41[v]);
  for (int v = 0; v < 4; ++v) b.D(kCoords[v][0]).D(kCoords[v][1]).D(kCoords[v][2]).D(0.5).D(0.5);
  b.I(3).I(1).I(0).S(5);
  for (int v = 4; v < 9; ++v) b.S(kTags41[v]);
  for (int v = 4; v < 9; ++v) b.D(kCoords[v][0]).D(kCoords[v][1]).D(kCoords[v][2]);
  b.Text("\n$EndNodes\n$Elements\n");
  b.S(3).S(6).S(1).S(6);
  auto tag = [](int node) { return kTags41[node - 1]; };
  b.I(2).I(1).I(2).S(3);
  b.S(1).S(tag(1)).S(tag(2)).S(tag(3)).S(2).S(tag(1)).S(tag(2)).S(tag(4));
  b.S(4).S(tag(1)).S(tag(3)).S(tag(4));
  b.I(3).I(1).I(4).S(2);
  b.S(3).S(tag(1)).S(tag(2)).S(tag(3)).S(tag(4)).S(6).S(tag(2)).S(tag(3)).S(tag(4)).S(tag(5));
  b.I(3).I(1).I(5).S(1).S(5);
  for (int v : {1, 2, 6, 3, 4, 7, 5, 8}) b.S(tag(v));
  b.Text("\n$EndElements\n");
  return b.str();
}

// ---- real files ----

void ExpectRealFile(const std::string& file, uint64_t tets) {
  std::string bytes = test::ReadShared(file);
  ASSERT_FALSE(bytes.empty());
  Result<RawMesh> r = ParseGmsh(bytes, file);
  ASSERT_TRUE(r.ok()) << r.message();
  test::ExpectConsistent(r.value());
  EXPECT_EQ(r->num_vertices(), NodesHeaderCount(bytes));
  EXPECT_EQ(r->num_tets(), tets);
  EXPECT_EQ(r->hexahedra + r->wedges + r->pyramids + r->other_volume_cells, 0u);
  EXPECT_EQ(r->source, file);
}

TEST(GmshReal, T5Voids) { ExpectRealFile("t5_voids_50k.msh", 57384); }
TEST(GmshReal, Trafo) { ExpectRealFile("trafo_h0.35.msh", 47892); }
TEST(GmshReal, ManyHoles) { ExpectRealFile("manyholes_h0.2.msh", 171712); }

TEST(GmshReal, T5VoidsFinishes) {
  std::string bytes = test::ReadShared("t5_voids_50k.msh");
  Result<RawMesh> r = ParseGmsh(bytes, "t5_voids_50k.msh");
  ASSERT_TRUE(r.ok()) << r.message();
  Result<TetMesh> mesh = FinishMesh(std::move(r).value());
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  EXPECT_EQ(mesh->input_cells, 57384u);
}

// ---- hand-made files ----

TEST(Gmsh, Ascii22) {
  Result<RawMesh> r = ParseGmsh(kAscii22, "a22.msh");
  ExpectHandMesh(r);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->notes.empty()) << r->notes[0];
}

TEST(Gmsh, Ascii22WithCrLf) {
  std::string crlf;
  for (char c : std::string(kAscii22)) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  ExpectHandMesh(ParseGmsh(crlf, "crlf.msh"));
}

TEST(Gmsh, Binary22BothEndians) {
  ExpectHandMesh(ParseGmsh(Binary22(false), "le.msh"));
  ExpectHandMesh(ParseGmsh(Binary22(true), "be.msh"));
}

TEST(Gmsh, Ascii41SparseTagsAndParametricNodes) { ExpectHandMesh(ParseGmsh(kAscii41, "a41.msh")); }

TEST(Gmsh, Binary41) { ExpectHandMesh(ParseGmsh(Binary41(), "b41.msh")); }

TEST(Gmsh, TenNodeTetsReadAsCorners) {
  std::string text = kAscii22;
  auto replace = [&](const std::string& from, const std::string& to) {
    size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("3 4 2 1 1 1 2 3 4\n", "3 11 2 1 1 1 2 3 4 6 7 8 9 6 7\n");
  replace("6 4 2 1 1 2 3 4 5\n", "6 11 2 1 1 2 3 4 5 9 8 7 6 9 8\n");
  Result<RawMesh> r = ParseGmsh(text, "tet10.msh");
  ExpectHandMesh(r);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(test::HasNote(r.value(), "read 2 10-node tetrahedra as their 4 corners"));
}

TEST(Gmsh, OtherVolumeTypesAreCounted) {
  std::string text = kAscii22;
  size_t at = text.find("$EndElements");
  text.insert(at, "7 6 2 0 1 1 2 3 4 5 6\n8 7 2 0 1 1 2 3 4 5\n9 88 2 0 1 1\n10 15 2 0 1 9\n");
  size_t count = text.find("\n6\n", text.find("$Elements"));
  text.replace(count, 3, "\n10\n");
  Result<RawMesh> r = ParseGmsh(text, "mixed.msh");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kWedge), 1u);
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kPyramid), 1u);
  EXPECT_EQ(r->other_volume_cells, 1u);
  EXPECT_EQ(r->ignored_elements, 4u);  // 3 triangles and a point
  EXPECT_EQ(test::TetCorners(r.value()), kExpectedTets);
}

const char kNodeData22[] = R"($NodeData
1
"temperature"
1
0.0
3
0
1
9
1 10
2 20
3 30
4 40
5 50
6 60
7 70
8 80
9 90.5
$EndNodeData
$NodeData
1
"velocity"
1
0.0
3
0
3
2
1 0 0 1
2 0 1 0
$EndNodeData
$NodeData
1
"partial"
0
3
0
1
2
3 -1
9 -2
$EndNodeData
)";

TEST(Gmsh, NodeData22ScalarsBecomeFields) {
  std::string text = std::string(kAscii22) + kNodeData22;
  Result<RawMesh> r = ParseGmsh(text, "data.msh");
  ASSERT_TRUE(r.ok()) << r.message();
  test::ExpectConsistent(r.value());
  ASSERT_EQ(r->fields.size(), 2u);
  EXPECT_EQ(r->fields[0].name, "temperature");
  EXPECT_EQ(r->fields[0].values[0], 10.0f);
  EXPECT_EQ(r->fields[0].values[8], 90.5f);
  EXPECT_EQ(r->fields[1].name, "partial");
  EXPECT_EQ(r->fields[1].values[2], -1.0f);
  EXPECT_EQ(r->fields[1].values[8], -2.0f);
  EXPECT_EQ(r->fields[1].values[0], 0.0f);
  EXPECT_TRUE(test::HasNote(r.value(), "'velocity'"));
  EXPECT_TRUE(test::HasNote(r.value(), "values for 2 of 9 nodes"));
}

TEST(Gmsh, NodeData41UsesSparseTags) {
  std::string text =
      std::string(kAscii41) +
      "$NodeData\n1\n\"p\"\n1\n0\n3\n0\n1\n2\n5000000000 7.5\n20 2.5\n$EndNodeData\n";
  Result<RawMesh> r = ParseGmsh(text, "data41.msh");
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(r->fields.size(), 1u);
  EXPECT_EQ(r->fields[0].name, "p");
  EXPECT_EQ(r->fields[0].values[4], 7.5f);
  EXPECT_EQ(r->fields[0].values[1], 2.5f);
}

// $ElementData: the volume elements' values by element tag, in their order among the volume
// cells (lower-dimensional elements' values dropped), in every variant of the format.
std::string ElementDataText(int first_tag = 1) {
  std::string s = "$ElementData\n1\n\"stress\"\n1\n0.0\n3\n0\n1\n6\n";
  for (int tag = 6; tag >= 1; --tag)
    s += std::to_string(tag == 1 ? first_tag : tag) + " " + std::to_string(10 * tag) + "\n";
  return s + "$EndElementData\n";
}

TEST(Gmsh, ElementDataBecomesCellFields) {
  struct Case {
    std::string name, text;
    std::vector<float> want;
  };
  Bin b;
  b.Text("$ElementData\n1\n\"stress\"\n1\n0.0\n3\n0\n1\n6\n");
  for (int tag = 1; tag <= 6; ++tag) b.I(tag).D(10.0 * tag);
  b.Text("\n$EndElementData\n");
  const std::vector<Case> cases = {
      {"ascii 2.2", std::string(kAscii22) + ElementDataText(), {30, 50, 60}},
      {"ascii 4.1", std::string(kAscii41) + ElementDataText(), {30, 60, 50}},
      {"binary 2.2", Binary22(false) + b.str(), {30, 50, 60}}};
  for (const Case& c : cases) {
    Result<RawMesh> r = ParseGmsh(c.text, "cells.msh");
    ASSERT_TRUE(r.ok()) << c.name << ": " << r.message();
    ASSERT_EQ(r->cell_fields.size(), 1u) << c.name;
    EXPECT_EQ(r->cell_fields[0].name, "stress");
    EXPECT_EQ(r->cell_fields[0].values, c.want) << c.name;
    test::ExpectConsistent(r.value());
  }
  // A tag $Elements does not define, and data before $Elements.
  Result<RawMesh> r = ParseGmsh(std::string(kAscii22) + ElementDataText(7), "bad.msh");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("bad.msh:"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("names element tag 7, which $Elements does not define"),
            std::string::npos)
      << r.message();
  std::string early = kAscii22;
  early.insert(early.find("$Elements"), ElementDataText());
  r = ParseGmsh(early, "early.msh");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_TRUE(r->cell_fields.empty());
  EXPECT_TRUE(test::HasNote(r.value(), "'stress': it comes before $Elements"));
}

TEST(Gmsh, NodeDataBinary22) {
  Bin b;
  b.Text("$NodeData\n1\n\"t\"\n1\n0.0\n3\n0\n1\n2\n").I(2).D(4.0).I(9).D(5.0);
  b.Text("\n$EndNodeData\n");
  Result<RawMesh> r = ParseGmsh(Binary22(false) + b.str(), "data.msh");
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(r->fields.size(), 1u);
  EXPECT_EQ(r->fields[0].values[1], 4.0f);
  EXPECT_EQ(r->fields[0].values[8], 5.0f);
}

TEST(Gmsh, UnknownSectionsAreSkipped) {
  std::string text = kAscii22;
  text.insert(text.find("$Nodes"), "$Comments\nnot $Nodes at all\n$EndComments\n");
  text += "$Periodic\n1\n$EndPeriodic\n";
  Result<RawMesh> r = ParseGmsh(text, "extra.msh");
  ExpectHandMesh(r);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(test::HasNote(r.value(), "$Comments"));
  EXPECT_TRUE(test::HasNote(r.value(), "$Periodic"));
}

// ---- errors ----

TEST(GmshErrors, UndefinedNodeTagAsciiNamesTheLine) {
  std::string text = kAscii22;
  size_t at = text.find("6 4 2 1 1 2 3 4 5");
  text.replace(at, 17, "6 4 2 1 1 2 3 4 99");
  Result<RawMesh> r = ParseGmsh(text, "bad.msh");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message().rfind(
                "bad.msh:" + std::to_string(test::LineOf(text, "6 4 2 1 1 2 3 4 99")) + ":", 0),
            0u)
      << r.message();
  EXPECT_NE(r.message().find("99"), std::string::npos) << r.message();
}

TEST(GmshErrors, UndefinedNodeTagBinaryNamesTheByte) {
  std::string bytes = Binary41();
  // Replace the last tet's 5000000000 (the first occurrence after the elements header).
  std::string tag5(8, '\0');
  uint64_t t = kTags41[4];
  std::memcpy(tag5.data(), &t, 8);
  size_t at = bytes.find(tag5, bytes.find("$Elements"));
  ASSERT_NE(at, std::string::npos);
  uint64_t bad = 77;
  std::memcpy(bytes.data() + at, &bad, 8);
  Result<RawMesh> r = ParseGmsh(bytes, "bad41.msh");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message().rfind("bad41.msh: byte " + std::to_string(at) + ":", 0), 0u) << r.message();
  EXPECT_NE(r.message().find("77"), std::string::npos) << r.message();
}

TEST(GmshErrors, TruncatedAscii) {
  std::string text = kAscii22;
  text.resize(text.find("5 1 1 1"));
  Result<RawMesh> r = ParseGmsh(text, "cut.msh");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message().rfind("cut.msh:", 0), 0u) << r.message();
  EXPECT_NE(r.message().find("truncated"), std::string::npos) << r.message();
}

TEST(GmshErrors, TruncatedBinary) {
  for (const std::string& full : {Binary22(false), Binary41()}) {
    std::string bytes = full.substr(0, full.find("$EndNodes") - 30);
    Result<RawMesh> r = ParseGmsh(bytes, "cut.msh");
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.message().rfind("cut.msh: byte ", 0), 0u) << r.message();
    EXPECT_NE(r.message().find("truncated"), std::string::npos) << r.message();
  }
}

TEST(GmshErrors, BinaryCountMismatchNamesTheByte) {
  std::string bytes = Binary22(false);
  size_t count = bytes.find("$Nodes\n9\n") + 7;
  bytes[count] = '8';  // one node fewer than the data holds
  Result<RawMesh> r = ParseGmsh(bytes, "count.msh");
  ASSERT_FALSE(r.ok());
  // The ninth node's bytes start at count + 2 + 8 * 28 = 273; its tag 9 reads as a tab.
  EXPECT_EQ(r.message().rfind("count.msh: byte 274:", 0), 0u) << r.message();
  EXPECT_NE(r.message().find("expected $EndNodes"), std::string::npos) << r.message();
}

TEST(GmshErrors, NanCoordinate) {
  std::string text = kAscii22;
  text.replace(text.find("5 1 1 1"), 7, "5 1 nan 1");
  Result<RawMesh> r = ParseGmsh(text, "nan.msh");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(
      r.message().rfind("nan.msh:" + std::to_string(test::LineOf(text, "5 1 nan 1")) + ":", 0), 0u)
      << r.message();
  EXPECT_NE(r.message().find("not finite"), std::string::npos) << r.message();

  Bin b;
  b.Text("$MeshFormat\n2.2 1 8\n").I(1).Text("\n$EndMeshFormat\n$Nodes\n1\n");
  b.I(1).D(0).D(std::numeric_limits<double>::infinity()).D(0).Text("\n$EndNodes\n");
  r = ParseGmsh(b.str(), "inf.msh");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message().rfind("inf.msh: byte ", 0), 0u) << r.message();
  EXPECT_NE(r.message().find("not finite"), std::string::npos) << r.message();
}

TEST(GmshErrors, UnsupportedVersionsSayHowToConvert) {
  for (const char* text :
       {"$MeshFormat\n4 0 8\n$EndMeshFormat\n", "$MeshFormat\n4.0 0 8\n$EndMeshFormat\n",
        "$MeshFormat\n3 0 8\n$EndMeshFormat\n", "$NOD\n1\n1 0 0 0\n$ENDNOD\n"}) {
    Result<RawMesh> r = ParseGmsh(text, "old.msh");
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_EQ(r.message().rfind("old.msh:", 0), 0u) << r.message();
    EXPECT_NE(r.message().find("2.2 and 4.1"), std::string::npos) << r.message();
    EXPECT_NE(r.message().find("-format msh22"), std::string::npos) << r.message();
    EXPECT_NE(r.message().find("-format msh41"), std::string::npos) << r.message();
  }
}

TEST(GmshErrors, OtherBadInputs) {
  struct Case {
    std::string text, expect;
  };
  std::string mesh = kAscii22;
  std::string unknown_type = mesh;
  unknown_type.replace(unknown_type.find("4 2 2 0 1 1 3 4"), 15, "4 77 2 0 1 1 3 4");
  std::string duplicate = mesh;
  duplicate.replace(duplicate.find("9 2 2 2"), 7, "8 2 2 2");
  std::string bad_marker = Binary22(false);
  bad_marker[bad_marker.find("8\n") + 2] = 7;
  const Case cases[] = {
      {"", "empty"},
      {"hello world\n", "not a Gmsh mesh"},
      {unknown_type, "unknown Gmsh element type 77"},
      {duplicate, "node tag 8 is defined twice"},
      {bad_marker, "endianness"},
      {mesh.substr(0, mesh.find("$Elements")), "no $Elements"},
      {"$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Comments\nno end\n", "has no $EndComments"},
      {"$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n99999999999\n", "more than the rest"},
  };
  for (const Case& c : cases)
    EXPECT_TRUE(test::FailsWith(ParseGmsh(c.text, "x.msh"), "x.msh", c.expect));
}

// ---- fuzz ----

// Half the cuts and garbles in the first 2 KB, where the headers are.
const test::FuzzStyle kGmshFuzz = {.noise = test::AllChars("0123456789-+.eE$\n \0\xff")};

TEST(GmshFuzz, TruncatedAndGarbled) {
  test::FuzzReader(kAscii22 + std::string(kNodeData22), "a22.msh", 200, 200, 1, kGmshFuzz,
                   ParseGmsh);
  test::FuzzReader(kAscii41, "a41.msh", 200, 200, 2, kGmshFuzz, ParseGmsh);
  test::FuzzReader(kAscii22 + ElementDataText(), "e22.msh", 200, 200, 10, kGmshFuzz, ParseGmsh);
  test::FuzzReader(kAscii41 + ElementDataText(), "e41.msh", 200, 200, 11, kGmshFuzz, ParseGmsh);
  test::FuzzReader(Binary22(false), "b22.msh", 200, 200, 3, kGmshFuzz, ParseGmsh);
  test::FuzzReader(Binary22(true), "b22be.msh", 100, 100, 4, kGmshFuzz, ParseGmsh);
  test::FuzzReader(Binary41(), "b41.msh", 200, 200, 5, kGmshFuzz, ParseGmsh);
  test::FuzzReader(test::ReadShared("t5_voids_50k.msh"), "t5_voids_50k.msh", 200, 200, 6, kGmshFuzz,
                   ParseGmsh);
  test::FuzzReader(test::ReadShared("trafo_h0.35.msh"), "trafo_h0.35.msh", 200, 200, 7, kGmshFuzz,
                   ParseGmsh);
  // manyholes is 10 MB: fewer variants of the whole file, more of a 300 KB prefix.
  std::string many = test::ReadShared("manyholes_h0.2.msh");
  test::FuzzReader(many, "manyholes_h0.2.msh", 20, 20, 8, kGmshFuzz, ParseGmsh);
  test::FuzzReader(many.substr(0, 300000), "manyholes_h0.2.msh", 100, 100, 9, kGmshFuzz, ParseGmsh);
}

}  // namespace
}  // namespace xmpvo
