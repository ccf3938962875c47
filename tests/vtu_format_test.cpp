// SPDX-License-Identifier: Apache-2.0
#include "engine/io/vtu_format.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "engine/io/base64.h"
#include "engine/io/file_bytes.h"
#include "engine/io/zlib_inflate.h"
#include "tests/reader_test_util.h"

namespace xmpvo {
namespace {

using test::Replace;
using test::SharedMesh;

// Two tets and a triangle (ignored) on 5 points.
const std::vector<double> kPositions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
const std::vector<int64_t> kConnectivity = {0, 1, 2, 3, 1, 2, 3, 4, 0, 1, 2};
const std::vector<int32_t> kOffsets = {4, 8, 11};
const std::vector<uint8_t> kTypes = {10, 10, 5};
const std::vector<float> kTemperature = {0.5f, 1.5f, 2.5f, 3.5f, 4.5f};
const std::vector<float> kVelocity(15, 1.0f);
const std::vector<int32_t> kCellIds = {7, 8, 9};

// A zlib stream as compress2 writes it, with a small window and hash table: the default
// ones cost a quarter megabyte each call, which the many tiny blocks here would pay.
std::string Deflate(const std::string& in) {
  z_stream zs{};
  EXPECT_EQ(deflateInit2(&zs, 6, Z_DEFLATED, 10, 2, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&zs, in.size()), '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  zs.avail_in = static_cast<uInt>(in.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

// How the test writer stores the binary arrays.
struct Options {
  std::string format = "ascii";  // ascii, binary or appended
  bool appended_base64 = false;
  bool uint64_header = false;
  bool big_endian = false;
  bool compressed = false;
  size_t block_size = 32768;
  bool separate_header = false;  // base64 header and data as two streams even uncompressed
};

// A small VTK XML writer for the tests, independent of the reader.
class VtuWriter {
 public:
  explicit VtuWriter(Options o) : o_(std::move(o)) {}

  template <class T>
  void Array(std::string& section, const char* type, const std::string& name, int ncomp,
             const std::vector<T>& values) {
    section += "        <DataArray type=\"" + std::string(type) + "\"";
    if (!name.empty()) section += " Name=\"" + name + "\"";
    if (ncomp != 1) section += " NumberOfComponents=\"" + std::to_string(ncomp) + "\"";
    section += " format=\"" + o_.format + "\"";
    if (o_.format == "ascii") {
      section += ">\n          ";
      for (const T& v : values) {
        char buf[40];
        std::snprintf(buf, sizeof buf, "%.17g ", static_cast<double>(v));
        section += buf;
      }
      section += "\n        </DataArray>\n";
      return;
    }
    std::string bytes;
    for (const T& v : values) Put(bytes, v);
    auto [header, data] = Encode(bytes);
    std::string text;
    if (o_.format == "appended") {
      if (o_.appended_base64) {
        section += " offset=\"" + std::to_string(appended_.size()) + "\">\n";
        appended_ += Base64(header, data);
      } else {
        section += " offset=\"" + std::to_string(appended_.size()) + "\">\n";
        appended_ += header + data;
      }
      section += "        </DataArray>\n";
    } else {
      section += ">\n          " + Base64(header, data) + "\n        </DataArray>\n";
    }
  }

  std::string File(const std::string& pieces) const {
    std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\"";
    s += std::string(" byte_order=\"") + (o_.big_endian ? "BigEndian" : "LittleEndian") + "\"";
    s += std::string(" header_type=\"") + (o_.uint64_header ? "UInt64" : "UInt32") + "\"";
    if (o_.compressed) s += " compressor=\"vtkZLibDataCompressor\"";
    s += ">\n  <UnstructuredGrid>\n" + pieces + "  </UnstructuredGrid>\n";
    if (o_.format == "appended") {
      s += std::string("  <AppendedData encoding=\"") + (o_.appended_base64 ? "base64" : "raw") +
           "\">\n   _" + appended_ + "\n  </AppendedData>\n";
    }
    return s + "</VTKFile>\n";
  }

  // One Piece of the test mesh; `with_fields` = false leaves PointData empty.
  std::string Piece(bool with_fields = true) {
    std::string s = "    <Piece NumberOfPoints=\"5\" NumberOfCells=\"3\">\n      <PointData>\n";
    if (with_fields) {
      Array(s, "Float32", "temperature", 1, kTemperature);
      Array(s, "Float32", "velocity", 3, kVelocity);
    }
    s += "      </PointData>\n      <CellData>\n";
    Array(s, "Int32", "id", 1, kCellIds);
    s += "      </CellData>\n      <Points>\n";
    Array(s, "Float64", "Points", 3, kPositions);
    s += "      </Points>\n      <Cells>\n";
    Array(s, "Int64", "connectivity", 1, kConnectivity);
    Array(s, "Int32", "offsets", 1, kOffsets);
    Array(s, "UInt8", "types", 1, kTypes);
    s += "      </Cells>\n    </Piece>\n";
    return s;
  }

 private:
  template <class T>
  void Put(std::string& out, T v) const {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (o_.big_endian == (std::endian::native == std::endian::little))
      for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    out.append(b, sizeof(T));
  }
  void PutHeader(std::string& out, uint64_t v) const {
    if (o_.uint64_header)
      Put(out, v);
    else
      Put(out, static_cast<uint32_t>(v));
  }
  // The header and the data that follow it, uncompressed or as zlib blocks.
  std::pair<std::string, std::string> Encode(const std::string& bytes) const {
    std::string header, data;
    if (!o_.compressed) {
      PutHeader(header, bytes.size());
      return {header, bytes};
    }
    size_t nblocks = (bytes.size() + o_.block_size - 1) / o_.block_size;
    std::vector<uint64_t> sizes;
    for (size_t b = 0; b < nblocks; ++b) {
      std::string out = Deflate(bytes.substr(b * o_.block_size, o_.block_size));
      sizes.push_back(out.size());
      data += out;
    }
    PutHeader(header, nblocks);
    PutHeader(header, o_.block_size);
    PutHeader(header, bytes.size() % o_.block_size);
    for (uint64_t s : sizes) PutHeader(header, s);
    return {header, data};
  }
  std::string Base64(const std::string& header, const std::string& data) const {
    if (o_.compressed || o_.separate_header) return EncodeBase64(header) + EncodeBase64(data);
    return EncodeBase64(header + data);
  }

  Options o_;
  std::string appended_;
};

std::string TestVtu(const Options& o) {
  VtuWriter w(o);
  std::string piece = w.Piece();
  return w.File(piece);
}

void ExpectTestMesh(const Options& o, const std::string& label) {
  std::string file = TestVtu(o);
  Result<RawMesh> r = ParseVtu(file, "t.vtu");
  ASSERT_TRUE(r.ok()) << label << ": " << r.message() << "\n" << file.substr(0, 3000);
  const RawMesh& raw = r.value();
  EXPECT_EQ(raw.source, "t.vtu");
  EXPECT_EQ(raw.positions, kPositions) << label;
  EXPECT_EQ(raw.tets, (std::vector<uint32_t>{0, 1, 2, 3, 1, 2, 3, 4})) << label;
  EXPECT_EQ(raw.ignored_elements, 1u) << label;
  ASSERT_EQ(raw.fields.size(), 1u) << label;
  EXPECT_EQ(raw.fields[0].name, "temperature");
  EXPECT_EQ(raw.fields[0].values, kTemperature) << label;
  EXPECT_TRUE(test::HasNote(raw, "velocity")) << label;
  // The cell array, for the two tets (the triangle's value is dropped).
  ASSERT_EQ(raw.cell_fields.size(), 1u) << label;
  EXPECT_EQ(raw.cell_fields[0].name, "id");
  EXPECT_EQ(raw.cell_fields[0].values, (std::vector<float>{7, 8})) << label;
}

TEST(Base64, Rfc4648Vectors) {
  const std::pair<const char*, const char*> vectors[] = {{"", ""},
                                                         {"f", "Zg=="},
                                                         {"fo", "Zm8="},
                                                         {"foo", "Zm9v"},
                                                         {"foob", "Zm9vYg=="},
                                                         {"fooba", "Zm9vYmE="},
                                                         {"foobar", "Zm9vYmFy"}};
  for (auto [plain, coded] : vectors) {
    EXPECT_EQ(EncodeBase64(plain), coded);
    std::string out;
    size_t bad = 0;
    ASSERT_TRUE(DecodeBase64(coded, SIZE_MAX, out, &bad)) << coded;
    EXPECT_EQ(out, plain);
  }
}

TEST(Base64, ConcatenatedStreamsWhitespaceAndErrors) {
  std::string out;
  size_t bad = 0;
  ASSERT_TRUE(DecodeBase64(" Zg==\n Zm8= Zm9v", SIZE_MAX, out, &bad));
  EXPECT_EQ(out, "ffofoo");
  out.clear();
  ASSERT_TRUE(DecodeBase64("Zm8", SIZE_MAX, out, &bad));  // unpadded last group
  EXPECT_EQ(out, "fo");
  out.clear();
  ASSERT_TRUE(DecodeBase64("Zm9vYmFy", 2, out, &bad));  // stops early
  EXPECT_EQ(out, "foo");
  out.clear();
  EXPECT_FALSE(DecodeBase64("Zm9v*mFy", SIZE_MAX, out, &bad));
  EXPECT_EQ(bad, 4u);
  out.clear();
  EXPECT_FALSE(DecodeBase64("Z===", SIZE_MAX, out, &bad));
  out.clear();
  EXPECT_FALSE(DecodeBase64("Zm9vY", SIZE_MAX, out, &bad));
}

TEST(ZlibInflate, ExactSizeOnly) {
  std::string plain(10000, 'x');
  for (size_t i = 0; i < plain.size(); i += 7) plain[i] = static_cast<char>(i);
  uLongf n = compressBound(plain.size());
  std::string packed(n, '\0');
  ASSERT_EQ(compress2(reinterpret_cast<Bytef*>(packed.data()), &n,
                      reinterpret_cast<const Bytef*>(plain.data()), plain.size(), 9),
            Z_OK);
  packed.resize(n);
  std::string out(plain.size(), '\0');
  std::string why;
  ASSERT_TRUE(InflateZlib(packed, plain.size(), out.data(), &why)) << why;
  EXPECT_EQ(out, plain);
  EXPECT_FALSE(InflateZlib(packed, plain.size() - 1, out.data(), &why));
  std::string big(plain.size() + 1, '\0');
  EXPECT_FALSE(InflateZlib(packed, plain.size() + 1, big.data(), &why));
  EXPECT_FALSE(InflateZlib(packed.substr(0, packed.size() / 2), plain.size(), out.data(), &why));
  std::string garbled = packed;
  garbled[packed.size() / 2] ^= 0x55;
  EXPECT_FALSE(InflateZlib(garbled, plain.size(), out.data(), &why));
  EXPECT_FALSE(InflateZlib("abc", 100000, big.data(), &why)) << "more than zlib can produce";
  // An empty stream.
  n = compressBound(0);
  std::string empty(n, '\0');
  ASSERT_EQ(compress2(reinterpret_cast<Bytef*>(empty.data()), &n, nullptr, 0, 6), Z_OK);
  empty.resize(n);
  EXPECT_TRUE(InflateZlib(empty, 0, big.data(), &why)) << why;
}

TEST(Vtu, ReadsAscii) { ExpectTestMesh({}, "ascii"); }

TEST(Vtu, ReadsInlineBase64) {
  for (bool uint64 : {false, true}) {
    for (bool big : {false, true}) {
      for (bool separate : {false, true}) {
        Options o;
        o.format = "binary";
        o.uint64_header = uint64;
        o.big_endian = big;
        o.separate_header = separate;
        ExpectTestMesh(o, "binary uint64=" + std::to_string(uint64) + " big=" +
                              std::to_string(big) + " separate=" + std::to_string(separate));
      }
    }
  }
}

TEST(Vtu, ReadsZlibCompressed) {
  for (const char* format : {"binary", "appended"}) {
    for (bool uint64 : {false, true}) {
      for (size_t block : {size_t{32768}, size_t{16}, size_t{8}}) {
        Options o;
        o.format = format;
        o.uint64_header = uint64;
        o.big_endian = block == 16;
        o.compressed = true;
        o.block_size = block;  // 8 divides every array: lastblocksize 0 means a full block
        ExpectTestMesh(o, std::string(format) + " zlib uint64=" + std::to_string(uint64) +
                              " block=" + std::to_string(block));
        o.appended_base64 = true;
        if (o.format == "appended") ExpectTestMesh(o, "appended base64 zlib");
      }
    }
  }
}

TEST(Vtu, ReadsAppendedRawAndBase64) {
  for (bool b64 : {false, true}) {
    for (bool uint64 : {false, true}) {
      for (bool big : {false, true}) {
        Options o;
        o.format = "appended";
        o.appended_base64 = b64;
        o.uint64_header = uint64;
        o.big_endian = big;
        ExpectTestMesh(o, "appended base64=" + std::to_string(b64) +
                              " uint64=" + std::to_string(uint64) + " big=" + std::to_string(big));
      }
    }
  }
}

TEST(Vtu, ConcatenatesPieces) {
  Options o;
  o.format = "appended";
  VtuWriter w(o);
  std::string first = w.Piece();
  std::string second = w.Piece();
  Result<RawMesh> r = ParseVtu(w.File(first + second), "two.vtu");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->num_vertices(), 10u);
  EXPECT_EQ(r->tets, (std::vector<uint32_t>{0, 1, 2, 3, 1, 2, 3, 4, 5, 6, 7, 8, 6, 7, 8, 9}));
  ASSERT_EQ(r->fields.size(), 1u);
  EXPECT_EQ(r->fields[0].values.size(), 10u);
  EXPECT_EQ(r->fields[0].values[9], 4.5f);
  // Cell arrays concatenate in the same order, each piece's volume cells only.
  ASSERT_EQ(r->cell_fields.size(), 1u);
  EXPECT_EQ(r->cell_fields[0].values, (std::vector<float>{7, 8, 7, 8}));

  VtuWriter w2(Options{});
  std::string with = w2.Piece(true);
  std::string without = w2.Piece(false);
  r = ParseVtu(w2.File(with + without), "two.vtu");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_TRUE(r->fields.empty());
  EXPECT_TRUE(test::HasNote(r.value(), "not in every Piece"));
}

TEST(Vtu, QuadraticTetsAndOtherCells) {
  std::string file = R"(<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">
<UnstructuredGrid><Piece NumberOfPoints="10" NumberOfCells="3">
<Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">
0 0 0 1 0 0 0 1 0 0 0 1 .5 0 0 .5 .5 0 0 .5 0 0 0 .5 .5 0 .5 0 .5 .5
</DataArray></Points>
<Cells>
<DataArray type="Int32" Name="connectivity" format="ascii">3 2 1 0 4 5 6 7 8 9  0 1 2 3 4 5 6 7</DataArray>
<DataArray type="Int32" Name="offsets" format="ascii">10 18 18</DataArray>
<DataArray type="UInt8" Name="types" format="ascii">24 12 0</DataArray>
</Cells></Piece></UnstructuredGrid></VTKFile>)";
  Result<RawMesh> r = ParseVtu(file, "q.vtu");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(test::TetCorners(r.value()), (std::vector<uint32_t>{3, 2, 1, 0}));
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kHex), 1u);
  EXPECT_EQ(r->ignored_elements, 1u);
  EXPECT_TRUE(test::HasNote(r.value(), "read 1 10-node tetrahedra as their 4 corners"));
}

// Every cell kind of vtk_cell_types.h, and a String point array (VTK writes label arrays
// this way), which is skipped with a note like any array that is not numeric.
TEST(Vtu, CountsEachCellKindAndSkipsStringArrays) {
  std::string file = R"(<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">
<UnstructuredGrid><Piece NumberOfPoints="4" NumberOfCells="7">
<PointData>
<DataArray type="String" Name="label" format="ascii">97 0 98 0 99 0 100 0</DataArray>
</PointData>
<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">
0 0 0 1 0 0 0 1 0 0 0 1
</DataArray></Points>
<Cells>
<DataArray type="Int64" Name="connectivity" format="ascii">
0 1 2 3  0 1 2 3 0 1  0 1 2 3 0  0 1 2 3 0 1 2 3  0 1 2 3 0 1 2 3 0 1 2 3 0 1 2 3 0 1 2 3  0 1 2  0
</DataArray>
<DataArray type="Int64" Name="offsets" format="ascii">4 10 15 23 43 46 47</DataArray>
<DataArray type="UInt8" Name="types" format="ascii">10 13 14 11 25 5 1</DataArray>
</Cells></Piece></UnstructuredGrid></VTKFile>)";
  Result<RawMesh> r = ParseVtu(file, "kinds.vtu");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(test::TetCorners(r.value()), (std::vector<uint32_t>{0, 1, 2, 3}));
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kWedge), 1u);
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kPyramid), 1u);
  EXPECT_EQ(test::CellCount(r.value(), CellShape::kHex), 2u);  // the voxel and the 20-node one
  EXPECT_EQ(r->other_volume_cells, 0u);
  EXPECT_EQ(r->ignored_elements, 2u);
  EXPECT_TRUE(r->fields.empty());
  EXPECT_TRUE(test::HasNote(r.value(), "skipped point array 'label' (type String)"));
}

struct BadCase {
  const char* label;
  std::string bytes;
  std::string expect;
};

TEST(Vtu, RejectsBadInput) {
  const std::string ascii = TestVtu({});
  Options zo;
  zo.format = "appended";
  zo.compressed = true;
  std::string bad_zlib = TestVtu(zo);
  // Garble the middle of the connectivity block (the fourth array in the appended data).
  size_t conn_offset =
      std::stoul(bad_zlib.substr(bad_zlib.find("offset=", bad_zlib.find("connectivity")) + 8));
  size_t data_start = bad_zlib.find('_', bad_zlib.find("<AppendedData")) + 1;
  for (int k = 0; k < 6; ++k) bad_zlib[data_start + conn_offset + 16 + 2 + k] ^= 0x5a;
  Options bo;
  bo.format = "binary";
  std::string b64 = TestVtu(bo);
  std::string bad_b64 = b64;
  bad_b64[bad_b64.find("format=\"binary\">", bad_b64.find("Points\"")) + 30] = '*';
  Options ao;
  ao.format = "appended";
  std::string appended = TestVtu(ao);

  const std::vector<BadCase> cases = {
      {"index out of range", Replace(ascii, "1 2 3 4 0 1 2", "1 2 3 7 0 1 2"),
       "DataArray 'connectivity': cell 1: vertex index 7 is out of range"},
      {"NaN point", Replace(ascii, "0 0 1 1 1 1", "0 0 1 nan 1 1"), "is not finite"},
      {"too few values", Replace(ascii, "4 8 11", "4 8"),
       "DataArray 'offsets' has 2 values, expected 3"},
      {"too many values", Replace(ascii, "4 8 11", "4 8 11 12"), "more than the expected 3"},
      {"offsets decrease", Replace(ascii, "4 8 11", "4 3 11"), "smaller than the one before"},
      {"float connectivity",
       Replace(ascii, "type=\"Int64\" Name=\"connectivity\"",
               "type=\"Float32\" Name=\"connectivity\""),
       "integer type"},
      {"unknown type", Replace(ascii, "UInt8", "Byte"), "unknown type \"Byte\""},
      {"unknown cell type", Replace(ascii, "10 10 5", "10 10 99"), "unknown VTK cell type 99"},
      {"tet with 3 ids", Replace(ascii, "10 10 5", "10 10 10"),
       "cell 2 has type 10 (tetrahedron) but 3 vertices"},
      {"truncated xml", ascii.substr(0, ascii.size() / 2), "XML error"},
      {"not xml", "# vtk DataFile Version 3.0\n", "XML error"},
      {"empty", "", "XML error"},
      {"polydata", Replace(ascii, "type=\"UnstructuredGrid\"", "type=\"PolyData\""),
       "UnstructuredGrid (.vtu), StructuredGrid (.vts)"},
      {"pvtu", Replace(ascii, "type=\"UnstructuredGrid\"", "type=\"PUnstructuredGrid\""), ".pvtu"},
      {"lz4", Replace(bad_zlib, "vtkZLibDataCompressor", "vtkLZ4DataCompressor"), "not supported"},
      {"bad zlib", bad_zlib,
       "DataArray 'connectivity': cannot decompress zlib block 1 of 1 (byte "},
      {"bad base64", bad_b64, "Points DataArray: invalid base64 character '*'"},
      {"header size", Replace(b64, ">\n          FAAA", ">\n          KQAA"),
       "DataArray 'temperature': its header says 41 bytes, expected 20"},
      {"offset past end", Replace(appended, "offset=\"0\"", "offset=\"99999\""), "past the end"},
      {"no piece counts", Replace(ascii, "NumberOfCells=\"3\"", ""), "no NumberOfCells attribute"},
      {"bad piece count", Replace(ascii, "NumberOfPoints=\"5\"", "NumberOfPoints=\"-5\""),
       "not a non-negative integer"},
      {"truncated appended",
       appended.substr(0, appended.find('_', appended.find("<AppendedData")) + 60), "truncated"},
      {"no underscore", Replace(appended, "   _", "   "), "must begin with '_'"},
  };
  for (const BadCase& c : cases)
    EXPECT_TRUE(test::FailsWith(ParseVtu(c.bytes, "bad.vtu"), "bad.vtu", c.expect)) << c.label;
  // ASCII errors carry the line: connectivity's values are on the line after its tag.
  Result<RawMesh> r = ParseVtu(Replace(ascii, "0 0 1 1 1 1", "0 0 1 nan 1 1"), "bad.vtu");
  size_t points_line =
      1 + std::count(ascii.begin(), ascii.begin() + ascii.find("Name=\"Points\""), '\n');
  EXPECT_EQ(r.message().rfind("bad.vtu:" + std::to_string(points_line + 1) + ":", 0), 0u)
      << r.message();
}

uint64_t Attribute(const std::string& bytes, const std::string& name) {
  size_t at = bytes.find(name + "=\"");
  EXPECT_NE(at, std::string::npos) << name;
  return std::stoull(bytes.substr(at + name.size() + 2, 20));
}

void CheckRealFile(const std::string& file, uint64_t tets, bool quadratic) {
  Result<std::string> bytes = ReadFileBytes(SharedMesh(file));
  ASSERT_TRUE(bytes.ok()) << bytes.message();
  EXPECT_EQ(Attribute(bytes.value(), "NumberOfCells"), tets);
  uint64_t points = Attribute(bytes.value(), "NumberOfPoints");
  Result<RawMesh> r = ParseVtu(bytes.value(), file);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->num_tets(), tets);
  EXPECT_EQ(r->num_vertices(), points);
  EXPECT_EQ(r->ignored_elements + r->hexahedra + r->other_volume_cells, 0u);
  for (uint32_t v : r->tets) ASSERT_LT(v, points);
  EXPECT_EQ(test::HasNote(r.value(), "10-node tetrahedra as their 4 corners"), quadratic);
}

TEST(Vtu, RealFileRaptor) { CheckRealFile("raptor.vtu", 19409, false); }
TEST(Vtu, RealFileOssicles) { CheckRealFile("ossicles.vtu", 5058, false); }
TEST(Vtu, RealFileKieferZlibQuadratic) {
  CheckRealFile("kiefer.vtu", 56786, true);
  Result<RawMesh> r = ParseVtu(ReadFileBytes(SharedMesh("kiefer.vtu")).value(), "kiefer.vtu");
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->cell_fields.size(), 1u);
  EXPECT_EQ(r->cell_fields[0].name, "Equivalent (von-Mises) Stress (psi)");
  EXPECT_EQ(r->cell_fields[0].values.size(), 56786u);
}

// Every variant must parse or fail with a message naming the file. A quarter of the cuts
// fall in the first 1 KB, half the garbles in the first 2 KB.
const test::FuzzStyle kVtuFuzz = {.head_cuts = test::FuzzStyle::HeadCuts::kFirstQuarter,
                                  .cut_head = 1024,
                                  .garble_head = 2048,
                                  .noise = "0123456789 -.\n<>\"=_/AZaz+",
                                  .expect_consistent = false};

TEST(VtuFuzz, TruncatedAndGarbled) {
  Options z;
  z.format = "binary";
  z.compressed = true;
  z.block_size = 16;
  test::FuzzReader(TestVtu(z), "inline-zlib.vtu", 200, 200, 1, kVtuFuzz, ParseVtu);
  Options a;
  a.format = "appended";
  a.uint64_header = true;
  test::FuzzReader(TestVtu(a), "appended-raw.vtu", 200, 200, 2, kVtuFuzz, ParseVtu);
  a.compressed = true;
  a.block_size = 24;
  test::FuzzReader(TestVtu(a), "appended-raw-zlib.vtu", 200, 200, 3, kVtuFuzz, ParseVtu);
  a.appended_base64 = true;
  test::FuzzReader(TestVtu(a), "appended-base64.vtu", 200, 200, 4, kVtuFuzz, ParseVtu);
  test::FuzzReader(TestVtu({}), "ascii.vtu", 200, 200, 5, kVtuFuzz, ParseVtu);
  const std::pair<const char*, int> files[] = {
      {"ossicles.vtu", 40}, {"raptor.vtu", 20}, {"kiefer.vtu", 15}};
  for (auto [file, n] : files) {
    Result<std::string> bytes = ReadFileBytes(SharedMesh(file));
    ASSERT_TRUE(bytes.ok()) << bytes.message();
    test::FuzzReader(bytes.value(), file, n, n, 6, kVtuFuzz, ParseVtu);
  }
}

}  // namespace
}  // namespace xmpvo
