// SPDX-License-Identifier: Apache-2.0
#include "engine/io/vtk_legacy_format.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "engine/io/file_bytes.h"
#include "tests/reader_test_util.h"

namespace xmpvo {
namespace {

using test::Replace;
using test::SharedMesh;

const std::vector<double> kPositions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
const std::vector<uint32_t> kTets = {0, 1, 2, 3, 1, 2, 3, 4};

// The two tets of kPositions/kTets with a point scalar and some data to skip.
constexpr const char* kTwoTets42 = R"(# vtk DataFile Version 4.2
two tets
ASCII
DATASET UNSTRUCTURED_GRID
POINTS 5 float
0 0 0 1 0 0 0 1 0
0 0 1 1 1 1
CELLS 2 10
4 0 1 2 3
4 1 2 3 4
CELL_TYPES 2
10
10
CELL_DATA 2
SCALARS cellid int 1
LOOKUP_TABLE default
0 1
POINT_DATA 5
SCALARS temperature float
LOOKUP_TABLE default
0.5 1.5 2.5 3.5 4.5
FIELD FieldData 2
density%20kg 1 5 double
10 11 12 13 14
velocity 3 5 float
1 0 0 1 0 0 1 0 0 1 0 0 1 0 0
VECTORS flow float
0 0 1 0 0 1 0 0 1 0 0 1 0 0 1
)";

// The same mesh in the 5.1 layout, with METADATA blocks and comments.
constexpr const char* kTwoTets51 = R"(# vtk DataFile Version 5.1
two tets, new layout
ASCII
DATASET UNSTRUCTURED_GRID
# a comment line
POINTS 5 double
0 0 0 1 0 0 0 1 0
0 0 1 1 1 1
METADATA
INFORMATION 0

CELLS 3 8
OFFSETS vtktypeint64
0 4 8
CONNECTIVITY vtktypeint64
0 1 2 3
1 2 3 4
CELL_TYPES 2
10 10
POINT_DATA 5
SCALARS temperature double 1
LOOKUP_TABLE default
0.5 1.5 2.5 3.5 4.5
METADATA
COMPONENT_NAMES
T

)";

// Builds binary legacy files: text lines and big-endian values.
class BigEndianWriter {
 public:
  BigEndianWriter& Text(const std::string& s) {
    out_ += s;
    return *this;
  }
  template <class T>
  BigEndianWriter& Put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (std::endian::native == std::endian::little)
      for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    out_.append(b, sizeof(T));
    return *this;
  }
  // A value of a binary string array as vtkDataWriter stores it: the length in
  // `length_bytes` (1, 2, 4 or 8) big-endian bytes, tagged in the top two bits, then the bytes.
  BigEndianWriter& VtkString(const std::string& s, int length_bytes) {
    const uint64_t n = s.size();
    if (length_bytes == 1) Put(static_cast<uint8_t>(0xC0 | n));
    if (length_bytes == 2) Put(static_cast<uint16_t>(0x8000 | n));
    if (length_bytes == 4) Put(static_cast<uint32_t>(0x40000000 | n));
    if (length_bytes == 8) Put(n);
    out_ += s;
    return *this;
  }
  const std::string& str() const { return out_; }

 private:
  std::string out_;
};

std::string TwoTetsBinary51() {
  BigEndianWriter w;
  w.Text("# vtk DataFile Version 5.1\nbinary\nBINARY\nDATASET UNSTRUCTURED_GRID\n");
  w.Text("POINTS 5 float\n");
  for (double p : kPositions) w.Put(static_cast<float>(p));
  w.Text("\nCELLS 3 8\nOFFSETS vtktypeint64\n");
  for (int64_t o : {0, 4, 8}) w.Put(o);
  w.Text("\nCONNECTIVITY vtktypeint64\n");
  for (uint32_t v : kTets) w.Put(static_cast<int64_t>(v));
  w.Text("\nCELL_TYPES 2\n");
  w.Put(int32_t{10}).Put(int32_t{10});
  w.Text("\nPOINT_DATA 5\nSCALARS temperature float 1\nLOOKUP_TABLE default\n");
  for (float v : {0.5f, 1.5f, 2.5f, 3.5f, 4.5f}) w.Put(v);
  w.Text("\n");
  return w.str();
}

// Version 3.0 binary like post.vtk: dataset FIELD first, old CELLS layout, FIELD point data.
std::string TwoTetsBinary30() {
  BigEndianWriter w;
  w.Text("# vtk DataFile Version 3.0\nvtk output\nBINARY\nDATASET UNSTRUCTURED_GRID\n");
  w.Text("FIELD FieldData 1\nProperties 1 4 float\n");
  for (float v : {1.f, 2.f, 3.f, 4.f}) w.Put(v);
  w.Text("\nPOINTS 5 double\n");
  for (double p : kPositions) w.Put(p);
  w.Text("\nCELLS 2 10\n");
  for (int t = 0; t < 2; ++t) {
    w.Put(int32_t{4});
    for (int k = 0; k < 4; ++k) w.Put(static_cast<int32_t>(kTets[4 * t + k]));
  }
  w.Text("\nCELL_TYPES 2\n");
  w.Put(int32_t{10}).Put(int32_t{10});
  w.Text("\nPOINT_DATA 5\nFIELD FieldData 2\nPressure 1 5 float\n");
  for (float v : {0.5f, 1.5f, 2.5f, 3.5f, 4.5f}) w.Put(v);
  w.Text("\nVelocity 3 5 double\n");
  for (int i = 0; i < 15; ++i) w.Put(double{1});
  w.Text("\n");
  return w.str();
}

void ExpectTwoTets(const RawMesh& raw) {
  EXPECT_EQ(raw.positions, kPositions);
  EXPECT_EQ(raw.tets, kTets);
  EXPECT_EQ(raw.hexahedra + raw.wedges + raw.pyramids + raw.other_volume_cells, 0u);
}

TEST(VtkLegacy, ReadsAscii42) {
  Result<RawMesh> r = ParseVtkLegacy(kTwoTets42, "two.vtk");
  ASSERT_TRUE(r.ok()) << r.message();
  ExpectTwoTets(r.value());
  EXPECT_EQ(r->source, "two.vtk");
  ASSERT_EQ(r->fields.size(), 2u);
  EXPECT_EQ(r->fields[0].name, "temperature");
  EXPECT_EQ(r->fields[0].values, (std::vector<float>{0.5f, 1.5f, 2.5f, 3.5f, 4.5f}));
  EXPECT_EQ(r->fields[1].name, "density kg");  // %20 decoded as VTK writes spaces
  EXPECT_EQ(r->fields[1].values, (std::vector<float>{10, 11, 12, 13, 14}));
  EXPECT_TRUE(test::HasNote(r.value(), "velocity"))
      << "3-component FIELD array skipped with a note";
  EXPECT_TRUE(test::HasNote(r.value(), "flow"));
  ASSERT_EQ(r->cell_fields.size(), 1u);  // CELL_DATA's scalar
  EXPECT_EQ(r->cell_fields[0].name, "cellid");
  EXPECT_EQ(r->cell_fields[0].values, (std::vector<float>{0, 1}));
}

TEST(VtkLegacy, ReadsAscii51WithOffsetsAndMetadata) {
  Result<RawMesh> r = ParseVtkLegacy(kTwoTets51, "two51.vtk");
  ASSERT_TRUE(r.ok()) << r.message();
  ExpectTwoTets(r.value());
  ASSERT_EQ(r->fields.size(), 1u);
  EXPECT_EQ(r->fields[0].values[4], 4.5f);
}

TEST(VtkLegacy, ReadsBinary51) {
  Result<RawMesh> r = ParseVtkLegacy(TwoTetsBinary51(), "bin51.vtk");
  ASSERT_TRUE(r.ok()) << r.message();
  ExpectTwoTets(r.value());
  ASSERT_EQ(r->fields.size(), 1u);
  EXPECT_EQ(r->fields[0].name, "temperature");
  EXPECT_EQ(r->fields[0].values[2], 2.5f);
}

TEST(VtkLegacy, ReadsBinary30WithFieldData) {
  Result<RawMesh> r = ParseVtkLegacy(TwoTetsBinary30(), "bin30.vtk");
  ASSERT_TRUE(r.ok()) << r.message();
  ExpectTwoTets(r.value());
  ASSERT_EQ(r->fields.size(), 1u);
  EXPECT_EQ(r->fields[0].name, "Pressure");
  EXPECT_EQ(r->fields[0].values, (std::vector<float>{0.5f, 1.5f, 2.5f, 3.5f, 4.5f}));
  EXPECT_TRUE(test::HasNote(r.value(), "Velocity"));
}

// kTwoTets42 with string arrays wherever VTK writes them: dataset FIELD data, a CELL_DATA
// FIELD, a one-component POINT_DATA FIELD array (which a numeric array would make a
// field), SCALARS and PEDIGREE_IDS. Values are lines, so empty lines and keyword-looking
// values are data.
std::string TwoTetsWithAsciiStrings() {
  std::string s = kTwoTets42;
  s = Replace(s, "POINTS 5 float",
              "FIELD FieldData 1\ntitle 1 1 string\nmy%20mesh\n\nPOINTS 5 float");
  s = Replace(s, "CELL_DATA 2\n",
              "CELL_DATA 2\nFIELD cells 1\nmaterial 1 2 utf8_string\n\nCELL_TYPES 2\n\n");
  s = Replace(s, "FIELD FieldData 2\n",
              "FIELD FieldData 3\nlabel 1 5 string\na\nb%20c\n\nPOINTS 9 float\n10 10\n\n");
  s += "SCALARS tag string 1\nLOOKUP_TABLE default\nx\ny\nz\n\n0 1 2\n";
  s += "PEDIGREE_IDS ids string\np0\np1\np2\np3\np4\n\n";
  return s;
}

TEST(VtkLegacy, SkipsAsciiStringArrays) {
  Result<RawMesh> r = ParseVtkLegacy(TwoTetsWithAsciiStrings(), "strings.vtk");
  ASSERT_TRUE(r.ok()) << r.message();
  ExpectTwoTets(r.value());
  ASSERT_EQ(r->fields.size(), 2u);
  EXPECT_EQ(r->fields[0].name, "temperature");
  EXPECT_EQ(r->fields[1].name, "density kg");
  EXPECT_EQ(r->fields[1].values, (std::vector<float>{10, 11, 12, 13, 14}));
  EXPECT_TRUE(
      test::HasNote(r.value(), "skipped string array 'title' in dataset FIELD data (1 values)"));
  EXPECT_TRUE(test::HasNote(r.value(), "skipped string array 'material' in CELL_DATA (2 values)"));
  EXPECT_TRUE(test::HasNote(r.value(), "skipped string array 'label' in POINT_DATA (5 values)"));
  EXPECT_TRUE(test::HasNote(r.value(), "skipped string array 'tag' in POINT_DATA (5 values)"));
  EXPECT_TRUE(test::HasNote(r.value(), "skipped string array 'ids' in POINT_DATA (5 values)"));
  // The one numeric CELL_DATA array is cell data.
  ASSERT_EQ(r->cell_fields.size(), 1u);
  EXPECT_EQ(r->cell_fields[0].name, "cellid");
  EXPECT_EQ(r->cell_fields[0].values, (std::vector<float>{0, 1}));
}

std::string TwoTetsWithBinaryStrings() {
  BigEndianWriter w;
  std::string bin = TwoTetsBinary51();
  size_t point_data = bin.find("POINT_DATA 5\n");
  w.Text(bin.substr(0, point_data));
  w.Text("CELL_DATA 2\nFIELD cells 1\nmaterial 1 2 string\n");
  w.VtkString("steel", 1).VtkString(std::string(100, 'x') + "\nCELLS 2 10\n", 2);
  w.Text("\nPOINT_DATA 5\nFIELD FieldData 1\nlabel 1 5 utf8_string\n");
  w.VtkString("", 1).VtkString(std::string(20000, '\n'), 4).VtkString("abc", 8);
  w.VtkString(std::string(63, 'y'), 1).VtkString(std::string(64, 'z'), 2);
  w.Text("\n");
  w.Text(bin.substr(point_data + 13));  // SCALARS temperature and its data
  return w.str();
}

TEST(VtkLegacy, SkipsBinaryStringArrays) {
  Result<RawMesh> r = ParseVtkLegacy(TwoTetsWithBinaryStrings(), "strings_bin.vtk");
  ASSERT_TRUE(r.ok()) << r.message();
  ExpectTwoTets(r.value());
  ASSERT_EQ(r->fields.size(), 1u);
  EXPECT_EQ(r->fields[0].name, "temperature");
  EXPECT_EQ(r->fields[0].values, (std::vector<float>{0.5f, 1.5f, 2.5f, 3.5f, 4.5f}));
  EXPECT_TRUE(test::HasNote(r.value(), "skipped string array 'material' in CELL_DATA (2 values)"));
  EXPECT_TRUE(test::HasNote(r.value(), "skipped string array 'label' in POINT_DATA (5 values)"));

  // Cut inside the 20000-byte value: the error names the byte where that value's data begins.
  std::string bytes = TwoTetsWithBinaryStrings();
  size_t value_data = bytes.find(std::string(100, '\n'));
  Result<RawMesh> cut = ParseVtkLegacy(bytes.substr(0, value_data + 500), "bad.vtk");
  ASSERT_FALSE(cut.ok());
  EXPECT_EQ(cut.message().rfind("bad.vtk: byte " + std::to_string(value_data) +
                                    ": truncated: string array 'label' needs 20000 bytes",
                                0),
            0u)
      << cut.message();
}

TEST(VtkLegacy, CountsOtherCells) {
  // 8 points; a tet, a hex, a voxel, a wedge, a pyramid, a quadratic hex (other volume),
  // a triangle, a line and a vertex.
  std::string file =
      "# vtk DataFile Version 2.0\nmixed\nASCII\nDATASET UNSTRUCTURED_GRID\n"
      "POINTS 8 int\n0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1\n"
      "CELLS 9 66\n4 0 1 2 4\n8 0 1 2 3 4 5 6 7\n8 0 1 3 2 4 5 7 6\n6 0 1 2 4 5 6\n"
      "5 0 1 2 3 4\n20 0 1 2 3 4 5 6 7 0 1 2 3 4 5 6 7 0 1 2 3\n3 0 1 2\n2 0 1\n1 0\n"
      "CELL_TYPES 9\n10 12 11 13 14 25 5 3 1\n";
  Result<RawMesh> r = ParseVtkLegacy(file, "mixed.vtk");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(test::TetCorners(r.value()), (std::vector<uint32_t>{0, 1, 2, 4}));
  // 12, 11 (a voxel) and 25 (20-node, read by its corners) are hexahedra.
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kHex), 3u);
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kWedge), 1u);
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kPyramid), 1u);
  EXPECT_EQ(r->other_volume_cells, 0u);
  EXPECT_TRUE(test::HasNote(r.value(), "read 1 higher-order cells"));
  // The voxel's corners come in face order: 0 1 3 2 4 5 7 6 of its list.
  EXPECT_EQ(std::vector<uint32_t>(r->cell_vertex.begin() + 12, r->cell_vertex.begin() + 20),
            (std::vector<uint32_t>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(r->ignored_elements, 3u);
}

TEST(VtkLegacy, OneHexahedron) {
  std::string file =
      "# vtk DataFile Version 3.0\nhex\nASCII\nDATASET UNSTRUCTURED_GRID\n"
      "POINTS 8 float\n0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1\n"
      "CELLS 1 9\n8 0 1 2 3 4 5 6 7\nCELL_TYPES 1\n12\n";
  Result<RawMesh> r = ParseVtkLegacy(file, "hex.vtk");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kHex), 1u);
  Result<TetMesh> mesh = FinishMesh(std::move(r).value());
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  EXPECT_EQ(mesh->num_tets(), 6u);
  EXPECT_EQ(mesh->input_cell_types.at(0).first, "hexahedron");
}

TEST(VtkLegacy, QuadraticTetAsCorners) {
  std::string file =
      "# vtk DataFile Version 3.0\nquadratic\nASCII\nDATASET UNSTRUCTURED_GRID\n"
      "POINTS 10 double\n0 0 0 1 0 0 0 1 0 0 0 1 .5 0 0 .5 .5 0 0 .5 0 0 0 .5 .5 0 .5 0 .5 .5\n"
      "CELLS 1 11\n10 3 2 1 0 4 5 6 7 8 9\nCELL_TYPES 1\n24\n";
  Result<RawMesh> r = ParseVtkLegacy(file, "quad.vtk");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->tets, (std::vector<uint32_t>{3, 2, 1, 0}));
  EXPECT_TRUE(test::HasNote(r.value(), "read 1 10-node tetrahedra as their 4 corners"));
}

struct BadCase {
  const char* label;
  std::string bytes;
  std::string expect;  // part of the message after the file name
};

TEST(VtkLegacy, RejectsBadInput) {
  const std::string good = kTwoTets42;
  std::string nan_binary = TwoTetsBinary51();
  {
    // Point 1's x (bytes after "POINTS 5 float\n" + 12) becomes NaN.
    size_t at = nan_binary.find("POINTS 5 float\n") + 15 + 12;
    const unsigned char nan_bits[4] = {0x7f, 0xc0, 0, 0};
    std::memcpy(nan_binary.data() + at, nan_bits, 4);
  }
  std::string bad_index_binary = TwoTetsBinary51();
  {
    size_t at = bad_index_binary.find("CONNECTIVITY vtktypeint64\n") + 26 + 8 * 5;
    bad_index_binary[at + 7] = 9;  // cell 1's vertex 0 becomes 9
  }
  const std::vector<BadCase> cases = {
      {"index out of range", Replace(good, "4 1 2 3 4", "4 1 2 3 5"),
       "bad.vtk:10: cell 1: vertex index 5"},
      {"negative index", Replace(good, "4 0 1 2 3", "4 0 -1 2 3"),
       "bad.vtk:9: cell 0: vertex index -1"},
      {"NaN coordinate", Replace(good, "0 0 1 1 1 1", "0 0 1 nan 1 1"),
       "bad.vtk:7: point coordinate is not finite"},
      {"inf coordinate", Replace(good, "0 0 1 1 1 1", "0 0 1 1 inf 1"), "bad.vtk:7:"},
      {"truncated", good.substr(0, good.find("CELL_TYPES") + 13), "bad.vtk:12: truncated file"},
      {"truncated in cells", good.substr(0, good.find("4 1 2 3 4")), "bad.vtk:"},
      {"wrong keyword", Replace(good, "CELL_TYPES", "CELL_TYPE"),
       "bad.vtk:11: unknown keyword 'CELL_TYPE'"},
      {"type count mismatch", Replace(good, "CELL_TYPES 2", "CELL_TYPES 3"),
       "bad.vtk:11: CELL_TYPES has 3"},
      {"tet with 3 ids", Replace(Replace(good, "4 1 2 3 4", "3 1 2 3"), "CELLS 2 10", "CELLS 2 9"),
       "bad.vtk:13: cell 1 has type 10 (tetrahedron) but 3 vertices"},
      {"unknown cell type", Replace(good, "10\n10", "10\n99"),
       "bad.vtk:13: cell 1 has unknown VTK cell type 99"},
      {"size too small", Replace(good, "CELLS 2 10", "CELLS 2 9"), "bad.vtk:"},
      {"huge count", Replace(good, "POINTS 5 float", "POINTS 500000000 float"),
       "bad.vtk:6: truncated file"},
      {"polydata", Replace(good, "UNSTRUCTURED_GRID", "POLYDATA"),
       "DATASET UNSTRUCTURED_GRID, STRUCTURED_GRID and RECTILINEAR_GRID are read"},
      {"not vtk", "solid cube\nfacet normal 0 0 1\n", "bad.vtk:1: not a VTK legacy file"},
      {"empty", "", "bad.vtk:1: not a VTK legacy file"},
      {"bad format", Replace(good, "ASCII", "TEXT"), "bad.vtk:3: expected ASCII or BINARY"},
      {"point data mismatch", Replace(good, "POINT_DATA 5", "POINT_DATA 4"),
       "bad.vtk:18: POINT_DATA 4"},
      {"string points", Replace(good, "POINTS 5 float", "POINTS 5 string"),
       "bad.vtk:5: 'string' values are not allowed here"},
      {"variant array", Replace(good, "density%20kg 1 5 double", "density 1 5 variant"),
       "bad.vtk:23: arrays of type 'variant' are not supported"},
      {"truncated string array",
       good.substr(0, good.find("POINT_DATA")) + "FIELD labels 1\nname 1 2 string\nfirst\n",
       "bad.vtk:21: truncated file: string array 'name' ends after 1 of 2 values"},
      {"NaN binary", nan_binary, "bad.vtk: byte "},
      {"index binary", bad_index_binary, "bad.vtk: byte "},
      {"truncated binary", TwoTetsBinary51().substr(0, TwoTetsBinary51().find("POINTS") + 25),
       "bad.vtk: byte "},
  };
  for (const BadCase& c : cases)
    EXPECT_TRUE(test::FailsWith(ParseVtkLegacy(c.bytes, "bad.vtk"), "bad.vtk", c.expect))
        << c.label;
  // The NaN in binary data is located at its byte: 4 header lines + POINTS line + 12.
  Result<RawMesh> r = ParseVtkLegacy(nan_binary, "bad.vtk");
  size_t at = nan_binary.find("POINTS 5 float\n") + 15 + 12;
  EXPECT_NE(r.message().find("byte " + std::to_string(at) + ":"), std::string::npos) << r.message();
}

// Counts from the header lines ("POINTS n", "CELLS n"), found independently of the reader.
uint64_t HeaderCount(const std::string& bytes, const std::string& keyword) {
  size_t at = bytes.find("\n" + keyword + " ");
  EXPECT_NE(at, std::string::npos) << keyword;
  return std::stoull(bytes.substr(at + keyword.size() + 2, 20));
}

void CheckRealFile(const std::string& file, uint64_t tets, uint64_t points, const char* field) {
  Result<std::string> bytes = ReadFileBytes(SharedMesh(file));
  ASSERT_TRUE(bytes.ok()) << bytes.message();
  EXPECT_EQ(HeaderCount(bytes.value(), "POINTS"), points);
  EXPECT_EQ(HeaderCount(bytes.value(), "CELLS"), tets);
  Result<RawMesh> r = ParseVtkLegacy(bytes.value(), file);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->num_tets(), tets);
  EXPECT_EQ(r->num_vertices(), points);
  EXPECT_EQ(r->ignored_elements + r->hexahedra + r->other_volume_cells, 0u);
  for (uint32_t v : r->tets) ASSERT_LT(v, points);
  if (field) {
    ASSERT_EQ(r->fields.size(), 1u);
    EXPECT_EQ(r->fields[0].name, field);
    EXPECT_EQ(r->fields[0].values.size(), points);
  } else {
    EXPECT_LE(r->fields.size(), 1u);
  }
}

TEST(VtkLegacy, RealFileSpx) { CheckRealFile("spx.vtk", 12936, 2896, "scalars"); }
TEST(VtkLegacy, RealFileTorus) { CheckRealFile("torus.vtk", 9216, 1800, nullptr); }
TEST(VtkLegacy, RealFilePostBinary) { CheckRealFile("post.vtk", 8750, 2288, "Pressure"); }

TEST(VtkLegacyWriter, RoundTrip) {
  TetMesh mesh;
  mesh.source = "builtin:test\nsecond line";
  mesh.positions = {0.1, 1.0 / 3.0, -2.5e-300, 1e300, 0, 0, 0, std::nextafter(1.0, 2.0),
                    0,   0,         0,         1,     1, 1, 1};
  mesh.tet_vertex = kTets;
  mesh.fields = {{"density", {0.1f, 0.2f, 1e-30f, 3.4e38f, -0.0f}},
                 {"with space%", {1, 2, 3, 4, 5}}};
  std::string path = testing::TempDir() + "/xmpvo_vtk_roundtrip.vtk";
  ASSERT_TRUE(WriteVtkLegacy(mesh, path).ok());
  Result<std::string> bytes = ReadFileBytes(path);
  ASSERT_TRUE(bytes.ok());
  EXPECT_EQ(bytes->rfind("# vtk DataFile Version 4.2\n", 0), 0u);
  Result<RawMesh> r = ParseVtkLegacy(bytes.value(), path);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->positions, mesh.positions);
  EXPECT_EQ(r->tets, mesh.tet_vertex);
  ASSERT_EQ(r->fields.size(), 2u);
  for (size_t f = 0; f < 2; ++f) {
    EXPECT_EQ(r->fields[f].name, mesh.fields[f].name);
    EXPECT_EQ(r->fields[f].values, mesh.fields[f].values);
  }
  std::filesystem::remove(path);

  mesh.fields[0].values.pop_back();
  Status bad = WriteVtkLegacy(mesh, path);
  EXPECT_FALSE(bad.ok());
  EXPECT_FALSE(std::filesystem::exists(path));
}

// Cuts and garbles each file many times: every parse must succeed or fail with a message
// naming the file. A quarter of the cuts fall in the first 512 bytes (header and keyword
// lines), half the garbles in the first 1 KB.
const test::FuzzStyle kVtkFuzz = {.head_cuts = test::FuzzStyle::HeadCuts::kFirstQuarter,
                                  .cut_head = 512,
                                  .garble_head = 1024,
                                  .noise = "0123456789 -.eE\n\t#%NnaIif",
                                  .expect_consistent = false};

TEST(VtkLegacyFuzz, TruncatedAndGarbled) {
  test::FuzzReader(TwoTetsBinary51(), "hand51.vtk", 200, 200, 1, kVtkFuzz, ParseVtkLegacy);
  test::FuzzReader(TwoTetsBinary30(), "hand30.vtk", 200, 200, 2, kVtkFuzz, ParseVtkLegacy);
  test::FuzzReader(kTwoTets42, "hand42.vtk", 200, 200, 3, kVtkFuzz, ParseVtkLegacy);
  test::FuzzReader(TwoTetsWithAsciiStrings(), "strings.vtk", 200, 200, 5, kVtkFuzz, ParseVtkLegacy);
  test::FuzzReader(TwoTetsWithBinaryStrings(), "strings_bin.vtk", 200, 200, 6, kVtkFuzz,
                   ParseVtkLegacy);
  for (const char* file : {"spx.vtk", "torus.vtk", "post.vtk", "PentaHexa.vtk"}) {
    Result<std::string> bytes = ReadFileBytes(SharedMesh(file));
    ASSERT_TRUE(bytes.ok()) << bytes.message();
    test::FuzzReader(bytes.value(), file, 60, 60, 4, kVtkFuzz, ParseVtkLegacy);
  }
}

}  // namespace
}  // namespace xmpvo
