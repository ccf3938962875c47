// SPDX-License-Identifier: Apache-2.0
#include "engine/io/vtk_legacy_format.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <new>
#include <stdexcept>
#include <vector>

#include "engine/io/byte_reader.h"
#include "engine/io/file_bytes.h"
#include "engine/io/parse_error.h"
#include "engine/io/text_scanner.h"
#include "engine/io/value_type.h"
#include "engine/io/vtk_cell_types.h"
#include "engine/mesh/structured_grid.h"

namespace xmpvo {

namespace {

// Binary data in a legacy file is big-endian.
constexpr bool kSwap = std::endian::native == std::endian::little;

bool LookupType(std::string_view token, ValueType& t) {
  struct Entry {
    const char* name;
    ValueKind kind;
    int size;
  };
  // vtkIdType is written as 4-byte int in binary files; long as 8 bytes (VTK on LP64).
  static constexpr Entry kTypes[] = {
      {"bit", ValueKind::kBit, 0},
      {"unsigned_char", ValueKind::kUInt, 1},
      {"char", ValueKind::kInt, 1},
      {"signed_char", ValueKind::kInt, 1},
      {"short", ValueKind::kInt, 2},
      {"unsigned_short", ValueKind::kUInt, 2},
      {"int", ValueKind::kInt, 4},
      {"unsigned_int", ValueKind::kUInt, 4},
      {"long", ValueKind::kInt, 8},
      {"unsigned_long", ValueKind::kUInt, 8},
      {"vtkidtype", ValueKind::kInt, 4},
      {"vtktypeint8", ValueKind::kInt, 1},
      {"vtktypeuint8", ValueKind::kUInt, 1},
      {"vtktypeint16", ValueKind::kInt, 2},
      {"vtktypeuint16", ValueKind::kUInt, 2},
      {"vtktypeint32", ValueKind::kInt, 4},
      {"vtktypeuint32", ValueKind::kUInt, 4},
      {"vtktypeint64", ValueKind::kInt, 8},
      {"vtktypeuint64", ValueKind::kUInt, 8},
      {"float", ValueKind::kFloat, 4},
      {"double", ValueKind::kFloat, 8},
      {"vtktypefloat32", ValueKind::kFloat, 4},
      {"vtktypefloat64", ValueKind::kFloat, 8},
  };
  for (const Entry& e : kTypes) {
    if (EqualsNoCase(token, e.name)) {
      t = {e.kind, e.size};
      return true;
    }
  }
  return false;
}

// VTK percent-encodes spaces and other unsafe characters in array names.
std::string DecodeName(std::string_view s) {
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && hex(s[i + 1]) >= 0 && hex(s[i + 2]) >= 0) {
      out.push_back(static_cast<char>(hex(s[i + 1]) * 16 + hex(s[i + 2])));
      i += 2;
    } else {
      out.push_back(s[i]);
    }
  }
  return out;
}

// The types VTK writes for vtkStringArray (labels, never geometry).
bool IsStringType(std::string_view token) {
  return EqualsNoCase(token, "string") || EqualsNoCase(token, "utf8_string");
}

std::string EncodeName(std::string_view s) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (char c : s) {
    auto u = static_cast<unsigned char>(c);
    if (u <= 32 || u >= 127 || c == '%' || c == '"') {
      out.push_back('%');
      out.push_back(kHex[u >> 4]);
      out.push_back(kHex[u & 15]);
    } else {
      out.push_back(c);
    }
  }
  return out.empty() ? std::string("scalars") : out;
}

class LegacyParser {
 public:
  LegacyParser(std::string_view bytes, const std::string& name)
      : bytes_(bytes), name_(name), sc_(bytes, name) {}

  RawMesh Parse();

 private:
  // Where an array's data begins, so a bad value found later can be located.
  struct ArrayStart {
    size_t offset = 0;
    int64_t line = 1;
    ValueType type;
  };
  enum class Attributes { kNone, kPoint, kCell };
  // The data type of an array that may be skipped: numeric, or strings.
  struct SkippableType {
    bool strings = false;
    ValueType type;  // when !strings
  };

  void ReadHeader();
  void ReadPoints();
  void ReadCells();
  void ReadCellTypes();
  void ReadDimensions();
  void ReadCoordinates(int axis);
  void ReadField(Attributes attr, uint64_t count);
  bool ReadAttribute(std::string_view key);
  void SkipMetadata();
  void SkipMetadataIfPresent();
  ValueType Type(std::string_view token);
  SkippableType TypeOrStrings(std::string_view token);
  void CheckCount(uint64_t count, const ValueType& t, const char* what);
  uint64_t Product(uint64_t a, uint64_t b, const char* what);
  std::string_view HeaderRest();
  template <class T>
  ArrayStart ReadArray(const ValueType& t, uint64_t count, const char* what, std::vector<T>* out,
                       bool finite = false);
  void SkipArray(const ValueType& t, uint64_t count, const char* what) {
    ReadArray<double>(t, count, what, nullptr);
  }
  void SkipStringArray(std::string_view name, uint64_t count);
  void AddPointField(std::string_view name, const ValueType& t, uint64_t count);
  void AddCellField(std::string_view name, const ValueType& t, uint64_t count);
  uint64_t NumFileCells() const;
  [[noreturn]] void FailAt(const ArrayStart& a, uint64_t index, const std::string& what) const;
  void Reposition(size_t offset);

  std::string_view bytes_;
  const std::string& name_;
  TextScanner sc_;
  bool binary_ = false;
  RawMesh raw_;
  bool have_points_ = false, have_cells_ = false, have_types_ = false;
  uint64_t num_points_ = 0;
  std::vector<int64_t> cell_offsets_;  // ncells + 1 begins into cell_ids_
  std::vector<int64_t> cell_ids_;
  ArrayStart ids_start_;
  bool old_cell_layout_ = false;  // the ids are interleaved with counts in the file
  Attributes attr_ = Attributes::kNone;
  uint64_t attr_count_ = 0;
  // CELL_DATA scalars with a value per cell of the file, and which of those cells are volume
  // cells (set by CELL_TYPES): only theirs are kept, at the end.
  std::vector<ScalarField> file_cell_fields_;
  std::vector<uint8_t> volume_cell_;
  // STRUCTURED_GRID / RECTILINEAR_GRID: DIMENSIONS and, for the latter, X/Y/Z_COORDINATES.
  bool structured_ = false, rectilinear_ = false, have_dims_ = false;
  std::array<uint64_t, 3> dims_{};
  std::vector<double> coords_[3];
  int have_coords_ = 0;
};

void LegacyParser::ReadDimensions() {
  if (!structured_ && !rectilinear_) sc_.Fail("DIMENSIONS in an UNSTRUCTURED_GRID");
  if (have_dims_) sc_.Fail("a second DIMENSIONS line");
  for (uint64_t& d : dims_) {
    d = sc_.Unsigned("grid dimension");
    if (d == 0 || d >= kNoCell)
      sc_.Fail("grid dimension " + std::to_string(d) + " is out of range");
  }
  (void)HeaderRest();
  if (dims_[0] * dims_[1] >= kNoCell || dims_[0] * dims_[1] * dims_[2] >= kNoCell)
    sc_.Fail("DIMENSIONS give more points than 32-bit indices can address");
  have_dims_ = true;
}

void LegacyParser::ReadCoordinates(int axis) {
  const char* name = axis == 0 ? "X_COORDINATES" : axis == 1 ? "Y_COORDINATES" : "Z_COORDINATES";
  if (!rectilinear_) sc_.Fail(std::string(name) + " outside a RECTILINEAR_GRID");
  if (!have_dims_) sc_.Fail(std::string(name) + " before DIMENSIONS");
  if (!coords_[axis].empty()) sc_.Fail(std::string("a second ") + name);
  const uint64_t n = sc_.Unsigned("number of coordinates");
  if (n != dims_[axis])
    sc_.Fail(std::string(name) + " " + std::to_string(n) + " does not match DIMENSIONS " +
             std::to_string(dims_[axis]));
  ValueType t = Type(sc_.Token("coordinate data type"));
  (void)HeaderRest();
  ReadArray<double>(t, n, "grid coordinate", &coords_[axis], /*finite=*/true);
  if (++have_coords_ < 3) return;
  raw_.positions.reserve(3 * dims_[0] * dims_[1] * dims_[2]);
  for (double z : coords_[2])
    for (double y : coords_[1])
      for (double x : coords_[0]) raw_.positions.insert(raw_.positions.end(), {x, y, z});
  num_points_ = dims_[0] * dims_[1] * dims_[2];
  have_points_ = true;
}

void LegacyParser::Reposition(size_t offset) {
  // Line numbers stay meaningful after binary data: count its newlines as an editor would.
  size_t start = sc_.offset();
  int64_t line = sc_.line() + std::count(bytes_.begin() + start, bytes_.begin() + offset, '\n');
  sc_ = TextScanner(bytes_.substr(offset), name_, line, offset);
}

void LegacyParser::FailAt(const ArrayStart& a, uint64_t index, const std::string& what) const {
  if (binary_) {
    uint64_t byte = a.type.kind == ValueKind::kBit
                        ? a.offset + index / 8
                        : a.offset + index * static_cast<uint64_t>(a.type.size);
    throw ParseError(name_ + ": byte " + std::to_string(byte) + ": " + what);
  }
  TextScanner s(bytes_.substr(a.offset), name_, a.line, a.offset);
  for (uint64_t i = 0; i < index && !s.AtEnd(); ++i) (void)s.Token("value");
  (void)s.PeekToken();  // moves to the value's line
  s.Fail(what);
}

ValueType LegacyParser::Type(std::string_view token) {
  ValueType t;
  if (LookupType(token, t)) return t;
  if (IsStringType(token))
    sc_.Fail("'" + std::string(token) + "' values are not allowed here: expected a numeric type");
  if (EqualsNoCase(token, "variant"))
    sc_.Fail("arrays of type 'variant' are not supported; remove the array");
  sc_.Fail("unknown data type '" + Printable(token) +
           "' (expected float, double, int, vtktypeint64, ...)");
}

LegacyParser::SkippableType LegacyParser::TypeOrStrings(std::string_view token) {
  if (IsStringType(token)) return {true, {}};
  return {false, Type(token)};
}

uint64_t LegacyParser::Product(uint64_t a, uint64_t b, const char* what) {
  if (b != 0 && a > std::numeric_limits<uint64_t>::max() / b)
    sc_.Fail(std::string(what) + ": size " + std::to_string(a) + " x " + std::to_string(b) +
             " is too large");
  return a * b;
}

// Counts are checked against what is left of the file before anything is allocated.
void LegacyParser::CheckCount(uint64_t count, const ValueType& t, const char* what) {
  uint64_t left = bytes_.size() - sc_.offset();
  bool fits = binary_ ? (t.kind == ValueKind::kBit ? count / 8 <= left
                                              : count <= left / static_cast<uint64_t>(t.size))
                      : count <= left / 2 + 1;  // each ASCII value takes a digit and a space
  if (!fits) {
    std::string what_is = std::string("truncated file: ") + std::to_string(count) + " " + what +
                          " values cannot fit in the " + std::to_string(left) + " bytes left";
    if (binary_)
      throw ParseError(name_ + ": byte " + std::to_string(sc_.offset()) + ": " + what_is);
    sc_.Fail(what_is);
  }
}

// The rest of a keyword line; binary data starts right after its newline.
std::string_view LegacyParser::HeaderRest() {
  std::string_view rest = sc_.RestOfLine();
  while (!rest.empty() && (rest.back() == ' ' || rest.back() == '\t')) rest.remove_suffix(1);
  while (!rest.empty() && (rest.front() == ' ' || rest.front() == '\t')) rest.remove_prefix(1);
  return rest;
}

template <class T>
LegacyParser::ArrayStart LegacyParser::ReadArray(const ValueType& t, uint64_t count,
                                                 const char* what, std::vector<T>* out,
                                                 bool finite) {
  constexpr bool kInts = std::is_same_v<T, int64_t>;
  if (kInts && t.kind == ValueKind::kFloat)
    sc_.Fail(std::string(what) + " values must have an integer type, not a floating-point one");
  CheckCount(count, t, what);
  if (out) out->reserve(out->size() + count);
  ArrayStart start{sc_.offset(), sc_.line(), t};
  if (!binary_) {
    for (uint64_t i = 0; i < count; ++i) {
      if constexpr (kInts) {
        int64_t v = sc_.Int(what);
        if (out) out->push_back(v);
      } else {
        double v = finite ? sc_.FiniteDouble(what) : sc_.Double(what);
        if (out) out->push_back(v);
      }
    }
    return start;
  }
  uint64_t nbytes =
      t.kind == ValueKind::kBit ? (count + 7) / 8 : count * static_cast<uint64_t>(t.size);
  ByteReader reader(bytes_.substr(start.offset), name_, start.offset);
  const char* p = reader.Bytes(nbytes, what).data();
  if (out) {
    for (uint64_t i = 0; i < count; ++i) {
      if (t.kind == ValueKind::kBit) {
        out->push_back(static_cast<T>((static_cast<unsigned char>(p[i / 8]) >> (7 - i % 8)) & 1));
      } else if constexpr (kInts) {
        out->push_back(LoadInt(p + i * t.size, t, kSwap));
      } else {
        double v = LoadDouble(p + i * t.size, t, kSwap);
        if (finite && !std::isfinite(v))
          FailAt(start, i,
                 std::string(what) + " is not finite (NaN or infinity); fix or remove the vertex");
        out->push_back(v);
      }
    }
  }
  Reposition(start.offset + nbytes);
  return start;
}

void LegacyParser::ReadHeader() {
  if (Status s = CheckVtkLegacyHead(sc_.RestOfLine(), name_); !s.ok()) throw ParseError(s.message());
  sc_.SkipLine();  // the title
  std::string_view format = sc_.Token("ASCII or BINARY");
  if (EqualsNoCase(format, "BINARY")) {
    binary_ = true;
  } else if (!EqualsNoCase(format, "ASCII")) {
    sc_.Fail("expected ASCII or BINARY, found '" + Printable(format) + "'");
  }
  sc_.Expect("DATASET");
  std::string_view type = sc_.Token("dataset type");
  structured_ = EqualsNoCase(type, "STRUCTURED_GRID");
  rectilinear_ = EqualsNoCase(type, "RECTILINEAR_GRID");
  if (!EqualsNoCase(type, "UNSTRUCTURED_GRID") && !structured_ && !rectilinear_)
    sc_.Fail("DATASET " + Printable(type) +
             " is not supported: DATASET UNSTRUCTURED_GRID, STRUCTURED_GRID and RECTILINEAR_GRID "
             "are read (convert the data to one of those)");
  (void)HeaderRest();
}

void LegacyParser::ReadPoints() {
  if (have_points_) sc_.Fail("a second POINTS section");
  uint64_t n = sc_.Unsigned("number of points");
  ValueType t = Type(sc_.Token("point data type"));
  (void)HeaderRest();
  if (n >= kNoCell)
    sc_.Fail(std::to_string(n) + " points are more than 32-bit indices can address");
  ReadArray<double>(t, 3 * n, "point coordinate", &raw_.positions, /*finite=*/true);
  num_points_ = n;
  have_points_ = true;
}

void LegacyParser::ReadCells() {
  if (have_cells_) sc_.Fail("a second CELLS section");
  if (!have_points_) sc_.Fail("CELLS before POINTS: this reader needs POINTS first");
  uint64_t a = sc_.Unsigned("number of cells");
  uint64_t b = sc_.Unsigned("size of the cell list");
  (void)HeaderRest();
  // Layout by content, not by version: some writers label either layout with any version.
  bool new_layout = binary_ ? (bytes_.size() - sc_.offset() >= 7 &&
                               EqualsNoCase(bytes_.substr(sc_.offset(), 7), "OFFSETS"))
                            : EqualsNoCase(sc_.PeekToken(), "OFFSETS");
  if (new_layout) {
    // CELLS ncells+1 nids, then OFFSETS (ncells+1 begins) and CONNECTIVITY arrays.
    if (a == 0) sc_.Fail("CELLS with OFFSETS needs at least one offset (number of cells + 1)");
    sc_.Expect("OFFSETS");
    ValueType ot = Type(sc_.Token("offsets data type"));
    (void)HeaderRest();
    ArrayStart offsets_start = ReadArray<int64_t>(ot, a, "cell offset", &cell_offsets_);
    SkipMetadataIfPresent();
    sc_.Expect("CONNECTIVITY");
    ValueType ct = Type(sc_.Token("connectivity data type"));
    (void)HeaderRest();
    ids_start_ = ReadArray<int64_t>(ct, b, "cell connectivity", &cell_ids_);
    if (cell_offsets_[0] != 0) FailAt(offsets_start, 0, "the first cell offset must be 0");
    for (uint64_t i = 1; i < a; ++i) {
      if (cell_offsets_[i] < cell_offsets_[i - 1] || static_cast<uint64_t>(cell_offsets_[i]) > b)
        FailAt(offsets_start, i,
               "cell offset " + std::to_string(cell_offsets_[i]) +
                   " is out of order or past the connectivity size " + std::to_string(b));
    }
    if (static_cast<uint64_t>(cell_offsets_[a - 1]) != b)
      FailAt(offsets_start, a - 1,
             "the last cell offset must equal the connectivity size " + std::to_string(b));
  } else {
    // CELLS ncells size, then per cell: count id id ...
    if (a > b)
      sc_.Fail("CELLS " + std::to_string(a) + " " + std::to_string(b) +
               ": the list is too short for that many cells");
    ValueType it{ValueKind::kInt, 4};
    std::vector<int64_t> flat;
    ids_start_ = ReadArray<int64_t>(it, b, "cell list", &flat);
    old_cell_layout_ = true;
    cell_offsets_.reserve(a + 1);
    cell_ids_.reserve(b - a);
    uint64_t pos = 0;
    for (uint64_t i = 0; i < a; ++i) {
      if (pos >= b)
        FailAt(ids_start_, pos,
               "the cell list (size " + std::to_string(b) + ") ends after " + std::to_string(i) +
                   " of " + std::to_string(a) + " cells");
      int64_t k = flat[pos];
      if (k < 0 || static_cast<uint64_t>(k) > b - pos - 1)
        FailAt(ids_start_, pos,
               "cell " + std::to_string(i) + " claims " + std::to_string(k) +
                   " vertices, more than the cell list holds");
      cell_offsets_.push_back(static_cast<int64_t>(cell_ids_.size()));
      cell_ids_.insert(cell_ids_.end(), flat.begin() + static_cast<ptrdiff_t>(pos + 1),
                       flat.begin() + static_cast<ptrdiff_t>(pos + 1 + static_cast<uint64_t>(k)));
      pos += 1 + static_cast<uint64_t>(k);
    }
    if (pos != b)
      FailAt(ids_start_, pos,
             "CELLS says the list has " + std::to_string(b) + " values but its " +
                 std::to_string(a) + " cells use " + std::to_string(pos));
    cell_offsets_.push_back(static_cast<int64_t>(cell_ids_.size()));
  }
  have_cells_ = true;
}

void LegacyParser::ReadCellTypes() {
  if (have_types_) sc_.Fail("a second CELL_TYPES section");
  if (!have_cells_) sc_.Fail("CELL_TYPES before CELLS");
  uint64_t n = sc_.Unsigned("number of cell types");
  uint64_t ncells = cell_offsets_.size() - 1;
  if (n != ncells)
    sc_.Fail("CELL_TYPES has " + std::to_string(n) + " entries but CELLS has " +
             std::to_string(ncells) + " cells");
  (void)HeaderRest();
  std::vector<int64_t> types;
  ArrayStart types_start =
      ReadArray<int64_t>(ValueType{ValueKind::kInt, 4}, n, "cell type", &types);
  uint64_t tets = 0, quadratic = 0, higher = 0;
  for (uint64_t i = 0; i < n; ++i) tets += IsTet(ClassifyVtkCell(types[i]).shape);
  volume_cell_.assign(n, 0);
  raw_.tets.reserve(4 * tets);
  for (uint64_t i = 0; i < n; ++i) {
    const VtkCellType ct = ClassifyVtkCell(types[i]);
    if (ct.shape == CellShape::kUnknown)
      FailAt(
          types_start, i,
          "cell " + std::to_string(i) + " has unknown VTK cell type " + std::to_string(types[i]));
    if (!IsSplittable(ct.shape)) {
      CountSkippedVtkCell(types[i], ct.shape, raw_);
      continue;
    }
    int64_t begin = cell_offsets_[i];
    int64_t size = cell_offsets_[i + 1] - begin;
    if (std::string e = VtkCellSizeError(ct, types[i], size); !e.empty())
      FailAt(types_start, i, "cell " + std::to_string(i) + " " + e);
    const int corners = CornerCount(ct.shape);
    quadratic += ct.shape == CellShape::kTet10;
    higher += ct.shape != CellShape::kTet10 && size != corners;
    volume_cell_[i] = 1;
    uint32_t c[12];
    for (int k = 0; k < corners; ++k) {
      const int64_t at_id = begin + VtkCornerPoint(ct, k);
      int64_t v = cell_ids_[static_cast<size_t>(at_id)];
      if (v < 0 || static_cast<uint64_t>(v) >= num_points_) {
        uint64_t at = static_cast<uint64_t>(at_id) + (old_cell_layout_ ? i + 1 : 0);
        FailAt(ids_start_, at,
               "cell " + std::to_string(i) + ": vertex index " + std::to_string(v) +
                   " is out of range (the file has " + std::to_string(num_points_) +
                   " points, numbered from 0)");
      }
      c[k] = static_cast<uint32_t>(v);
    }
    raw_.AddCell(ct.shape, c);
  }
  NoteHigherOrderVtkCells(higher, raw_);
  NoteQuadraticVtkTets(quadratic, raw_);
  have_types_ = true;
}

void LegacyParser::SkipMetadata() {
  // METADATA, then COMPONENT_NAMES / INFORMATION lines, ended by an empty line.
  (void)sc_.RestOfLine();
  while (sc_.offset() < bytes_.size()) {
    std::string_view line = sc_.RestOfLine();
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) break;
  }
}

void LegacyParser::SkipMetadataIfPresent() {
  if (EqualsNoCase(sc_.PeekToken(), "METADATA")) {
    (void)sc_.Token("METADATA");
    SkipMetadata();
  }
}

// A string array's data starts on the line after its header. VTK writes (vtkDataWriter)
// ASCII values one per line, %XX-encoded, so an empty string is an empty line; BINARY
// values as a big-endian length then the bytes, where the top two bits of the first byte
// give the length's size: 11 one byte, 10 two, 01 four (the rest of those bits is the
// length), 00 eight.
void LegacyParser::SkipStringArray(std::string_view name, uint64_t count) {
  const std::string what = "string array '" + Printable(DecodeName(name)) + "'";
  // Nothing is allocated, and every value consumes a byte or fails at the end of the file.
  if (!binary_) {
    for (uint64_t i = 0; i < count; ++i) {
      if (sc_.offset() >= bytes_.size())
        sc_.Fail("truncated file: " + what + " ends after " + std::to_string(i) + " of " +
                 std::to_string(count) + " values");
      sc_.SkipLine();
    }
  } else {
    ByteReader reader(bytes_.substr(sc_.offset()), name_, sc_.offset());
    for (uint64_t i = 0; i < count; ++i) {
      static constexpr int kMoreLengthBytes[4] = {7, 3, 1, 0};  // by the top two bits
      const auto first = reader.Read<uint8_t>(true, what.c_str());
      uint64_t length = first & 0x3f;
      for (int b = 0; b < kMoreLengthBytes[first >> 6]; ++b)
        length = (length << 8) | reader.Read<uint8_t>(true, what.c_str());
      reader.Skip(length, what.c_str());
    }
    Reposition(reader.offset());
  }
  const char* where = attr_ == Attributes::kPoint  ? "POINT_DATA"
                      : attr_ == Attributes::kCell ? "CELL_DATA"
                                                   : "dataset FIELD data";
  raw_.notes.push_back("skipped " + what + " in " + where + " (" + std::to_string(count) +
                       " values): string arrays are not read");
}

void LegacyParser::AddPointField(std::string_view name, const ValueType& t, uint64_t count) {
  std::vector<double> values;
  ReadArray<double>(t, count, "point data", &values);
  ScalarField field;
  field.name = DecodeName(name);
  field.values.reserve(values.size());
  for (double v : values) field.values.push_back(static_cast<float>(v));
  raw_.fields.push_back(std::move(field));
}

void LegacyParser::AddCellField(std::string_view name, const ValueType& t, uint64_t count) {
  std::vector<double> values;
  ReadArray<double>(t, count, "cell data", &values);
  ScalarField field;
  field.name = DecodeName(name);
  field.values.reserve(values.size());
  for (double v : values) field.values.push_back(static_cast<float>(v));
  file_cell_fields_.push_back(std::move(field));
}

// The cells CELL_DATA describes: CELLS's, or a structured grid's hexahedra.
uint64_t LegacyParser::NumFileCells() const {
  if (structured_ || rectilinear_) {
    uint64_t n = 1;
    for (uint64_t d : dims_) n *= d > 1 ? d - 1 : 0;
    return n;
  }
  return cell_offsets_.empty() ? 0 : cell_offsets_.size() - 1;
}

// FIELD name k, then k arrays "name ncomp ntuples type" with their data.
void LegacyParser::ReadField(Attributes attr, uint64_t count) {
  (void)sc_.Token("field name");
  uint64_t arrays = sc_.Unsigned("number of field arrays");
  (void)HeaderRest();
  for (uint64_t a = 0; a < arrays; ++a) {
    std::string_view array_name = sc_.Token("field array name");
    if (EqualsNoCase(array_name, "NULL_ARRAY")) {  // VTK's placeholder for a missing array
      (void)HeaderRest();
      continue;
    }
    uint64_t ncomp = sc_.Unsigned("number of components");
    uint64_t ntuples = sc_.Unsigned("number of tuples");
    SkippableType t = TypeOrStrings(sc_.Token("field array data type"));
    (void)HeaderRest();
    uint64_t n = Product(ncomp, ntuples, "field array");
    if (t.strings) {
      SkipStringArray(array_name, n);
    } else if (attr == Attributes::kPoint && ncomp == 1 && ntuples == count) {
      AddPointField(array_name, t.type, n);
    } else if (attr == Attributes::kCell && ncomp == 1 && ntuples == count) {
      AddCellField(array_name, t.type, n);
    } else {
      if (attr != Attributes::kNone)
        raw_.notes.push_back(std::string("skipped ") +
                             (attr == Attributes::kPoint ? "point" : "cell") + " array '" +
                             DecodeName(array_name) + "' (" + std::to_string(ncomp) +
                             " components, " + std::to_string(ntuples) + " tuples)");
      SkipArray(t.type, n, "field array");
    }
    SkipMetadataIfPresent();
  }
}

// The attribute sections of POINT_DATA / CELL_DATA; false when `key` is none of them.
bool LegacyParser::ReadAttribute(std::string_view key) {
  const bool point = attr_ == Attributes::kPoint;
  const uint64_t n = attr_count_;
  auto skipped = [&](std::string_view kind, std::string_view name) {
    raw_.notes.push_back(std::string("skipped ") + (point ? "point " : "cell ") + std::string(kind) +
                         " '" + DecodeName(name) + "'");
  };
  if (EqualsNoCase(key, "SCALARS")) {
    std::string name(sc_.Token("scalars name"));
    SkippableType t = TypeOrStrings(sc_.Token("scalars data type"));
    std::string_view rest = HeaderRest();
    int64_t ncomp = 1;
    if (!rest.empty() && (!ParseInt(rest, ncomp) || ncomp < 1))
      sc_.Fail("expected the number of components after SCALARS, found '" + Printable(rest) + "'");
    sc_.Expect("LOOKUP_TABLE");
    (void)sc_.Token("lookup table name");
    (void)HeaderRest();
    uint64_t count = Product(n, static_cast<uint64_t>(ncomp), "SCALARS");
    if (t.strings) {
      SkipStringArray(name, count);
    } else if (ncomp == 1) {
      if (point)
        AddPointField(name, t.type, count);
      else
        AddCellField(name, t.type, count);
    } else {
      skipped("scalars", name);
      SkipArray(t.type, count, "scalars");
    }
  } else if (EqualsNoCase(key, "COLOR_SCALARS")) {
    std::string name(sc_.Token("color scalars name"));
    uint64_t m = sc_.Unsigned("number of color components");
    (void)HeaderRest();
    skipped("color scalars", name);
    SkipArray(binary_ ? ValueType{ValueKind::kUInt, 1} : ValueType{ValueKind::kFloat, 4},
              Product(n, m, "COLOR_SCALARS"), "color scalars");
  } else if (EqualsNoCase(key, "LOOKUP_TABLE")) {
    (void)sc_.Token("lookup table name");
    uint64_t size = sc_.Unsigned("lookup table size");
    (void)HeaderRest();
    SkipArray(binary_ ? ValueType{ValueKind::kUInt, 1} : ValueType{ValueKind::kFloat, 4},
              Product(size, 4, "LOOKUP_TABLE"), "lookup table");
  } else if (EqualsNoCase(key, "VECTORS") || EqualsNoCase(key, "NORMALS") ||
             EqualsNoCase(key, "TENSORS") || EqualsNoCase(key, "TENSORS6") ||
             EqualsNoCase(key, "GLOBAL_IDS") || EqualsNoCase(key, "PEDIGREE_IDS") ||
             EqualsNoCase(key, "EDGE_FLAGS") || EqualsNoCase(key, "TEXTURE_COORDINATES")) {
    std::string kind(key);
    std::string name(sc_.Token("array name"));
    uint64_t ncomp = EqualsNoCase(key, "VECTORS") || EqualsNoCase(key, "NORMALS") ? 3
                     : EqualsNoCase(key, "TENSORS")                               ? 9
                     : EqualsNoCase(key, "TENSORS6")                              ? 6
                                                                                  : 1;
    if (EqualsNoCase(key, "TEXTURE_COORDINATES")) ncomp = sc_.Unsigned("texture dimension");
    // String arrays appear here as PEDIGREE_IDS.
    SkippableType t = TypeOrStrings(sc_.Token("data type"));
    (void)HeaderRest();
    for (char& c : kind) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    const uint64_t count = Product(n, ncomp, kind.c_str());
    if (t.strings) {
      SkipStringArray(name, count);
    } else {
      skipped(kind, name);
      SkipArray(t.type, count, kind.c_str());
    }
  } else {
    return false;
  }
  SkipMetadataIfPresent();
  return true;
}

RawMesh LegacyParser::Parse() {
  raw_.source = name_;
  ReadHeader();
  while (!sc_.AtEnd()) {
    std::string_view key = sc_.Token("keyword");
    if (key.front() == '#') {
      sc_.SkipLine();
    } else if (EqualsNoCase(key, "POINTS")) {
      ReadPoints();
    } else if (EqualsNoCase(key, "CELLS")) {
      ReadCells();
    } else if (EqualsNoCase(key, "CELL_TYPES")) {
      ReadCellTypes();
    } else if (EqualsNoCase(key, "DIMENSIONS")) {
      ReadDimensions();
    } else if (EqualsNoCase(key, "X_COORDINATES") || EqualsNoCase(key, "Y_COORDINATES") ||
               EqualsNoCase(key, "Z_COORDINATES")) {
      ReadCoordinates(std::toupper(static_cast<unsigned char>(key.front())) - 'X');
    } else if (EqualsNoCase(key, "POINT_DATA") || EqualsNoCase(key, "CELL_DATA")) {
      bool point = EqualsNoCase(key, "POINT_DATA");
      uint64_t n = sc_.Unsigned(point ? "number of points" : "number of cells");
      if (point && (!have_points_ || n != num_points_))
        sc_.Fail("POINT_DATA " + std::to_string(n) + " does not match POINTS " +
                 (have_points_ ? std::to_string(num_points_) : std::string("(none before it)")));
      if (!point && have_cells_ && n != cell_offsets_.size() - 1)
        sc_.Fail("CELL_DATA " + std::to_string(n) + " does not match CELLS " +
                 std::to_string(cell_offsets_.size() - 1));
      if (!point && (structured_ || rectilinear_) && have_dims_ && n != NumFileCells())
        sc_.Fail("CELL_DATA " + std::to_string(n) + " does not match the " +
                 std::to_string(NumFileCells()) + " cells of DIMENSIONS " +
                 std::to_string(dims_[0]) + " x " + std::to_string(dims_[1]) + " x " +
                 std::to_string(dims_[2]));
      if (!point && !have_cells_ && !(structured_ || rectilinear_))
        sc_.Fail("CELL_DATA before CELLS: cell data describes the cells read before it");
      (void)HeaderRest();
      attr_ = point ? Attributes::kPoint : Attributes::kCell;
      attr_count_ = n;
    } else if (EqualsNoCase(key, "METADATA")) {
      SkipMetadata();
    } else if (EqualsNoCase(key, "FIELD")) {
      ReadField(attr_, attr_count_);
    } else if (attr_ == Attributes::kNone || !ReadAttribute(key)) {
      sc_.Fail(
          "unknown keyword '" + Printable(key) + "'" +
          (attr_ == Attributes::kNone
               ? std::string(" (expected POINTS, CELLS, CELL_TYPES, "
                             "POINT_DATA or CELL_DATA)")
               : std::string(" in ") + (attr_ == Attributes::kPoint ? "POINT_DATA" : "CELL_DATA")));
    }
  }
  if ((structured_ || rectilinear_) && !have_dims_) sc_.Fail("no DIMENSIONS line");
  if (!have_points_)
    sc_.Fail(rectilinear_ ? "no X_, Y_ and Z_COORDINATES (truncated file?)"
                          : "no POINTS section (truncated file?)");
  if (structured_ || rectilinear_) {
    if (num_points_ != dims_[0] * dims_[1] * dims_[2])
      sc_.Fail("POINTS " + std::to_string(num_points_) + " does not match DIMENSIONS " +
               std::to_string(dims_[0]) + " x " + std::to_string(dims_[1]) + " x " +
               std::to_string(dims_[2]));
    AddGridBlock(raw_, dims_, 0, {}, 0, GridSplit{});
  }
  if (have_cells_ && !have_types_) sc_.Fail("CELLS without CELL_TYPES (truncated file?)");
  // Cell data of the volume cells, numbered as they are (lower-dimensional ones dropped).
  for (ScalarField& f : file_cell_fields_) {
    if (!volume_cell_.empty()) {
      size_t kept = 0;
      for (size_t i = 0; i < f.values.size(); ++i)
        if (volume_cell_[i]) f.values[kept++] = f.values[i];
      f.values.resize(kept);
    }
    raw_.cell_fields.push_back(std::move(f));
  }
  return std::move(raw_);
}

void AppendNumber(std::string& out, const char* format, double v) {
  char buf[40];
  int n = std::snprintf(buf, sizeof buf, format, v);
  out.append(buf, static_cast<size_t>(n));
}

}  // namespace

Status CheckVtkLegacyHead(std::string_view head, const std::string& name) {
  constexpr std::string_view kMagic = "# vtk DataFile Version";
  const std::string_view first = head.substr(0, head.find('\n'));
  const size_t lead = first.find_first_not_of(" \t");
  if (lead == std::string_view::npos || first.size() - lead < kMagic.size() ||
      !EqualsNoCase(first.substr(lead, kMagic.size()), kMagic))
    return Status::Error(name + ":1: not a VTK legacy file: the first line must be '" +
                         std::string(kMagic) + " x.x'");
  return Status::Ok();
}

Result<RawMesh> ParseVtkLegacy(std::string_view bytes, const std::string& name) {
  return CatchParseErrors(name,
                          [&]() -> Result<RawMesh> { return LegacyParser(bytes, name).Parse(); });
}

Status WriteVtkLegacy(const TetMesh& mesh, const std::string& path) {
  const uint32_t nv = mesh.num_vertices(), nt = mesh.num_tets();
  for (const ScalarField& f : mesh.fields) {
    if (f.values.size() != nv)
      return Status::Error(path + ": cannot write field '" + f.name + "': it has " +
                           std::to_string(f.values.size()) + " values for " + std::to_string(nv) +
                           " vertices");
  }
  std::string out;
  out.reserve(size_t{nv} * 72 + size_t{nt} * 40 + mesh.fields.size() * size_t{nv} * 16 + 256);
  std::string title = "xmpvo mesh from " + mesh.source;
  for (char& c : title)
    if (c == '\n' || c == '\r') c = ' ';
  if (title.size() > 250) title.resize(250);  // the format allows 256 characters
  out += "# vtk DataFile Version 4.2\n" + title + "\nASCII\nDATASET UNSTRUCTURED_GRID\n";
  out += "POINTS " + std::to_string(nv) + " double\n";
  for (uint32_t v = 0; v < nv; ++v) {
    const double* p = mesh.position(v);
    for (int k = 0; k < 3; ++k) {
      AppendNumber(out, "%.17g", p[k]);
      out += k < 2 ? ' ' : '\n';
    }
  }
  out += "CELLS " + std::to_string(nt) + " " + std::to_string(uint64_t{nt} * 5) + "\n";
  for (uint32_t t = 0; t < nt; ++t) {
    const uint32_t* c = mesh.tet(t);
    out += "4 " + std::to_string(c[0]) + " " + std::to_string(c[1]) + " " + std::to_string(c[2]) +
           " " + std::to_string(c[3]) + "\n";
  }
  out += "CELL_TYPES " + std::to_string(nt) + "\n";
  for (uint32_t t = 0; t < nt; ++t) out += "10\n";
  if (!mesh.fields.empty()) {
    out += "POINT_DATA " + std::to_string(nv) + "\n";
    for (const ScalarField& f : mesh.fields) {
      out += "SCALARS " + EncodeName(f.name) + " float 1\nLOOKUP_TABLE default\n";
      for (float v : f.values) {
        AppendNumber(out, "%.9g", static_cast<double>(v));  // 9 digits round-trip a float
        out += '\n';
      }
    }
  }
  // Cell data per tet written: each carries the value of the input cell it was cut from.
  if (!mesh.cell_fields.empty()) {
    out += "CELL_DATA " + std::to_string(nt) + "\n";
    for (const ScalarField& f : mesh.cell_fields) {
      out += "SCALARS " + EncodeName(f.name) + " float 1\nLOOKUP_TABLE default\n";
      for (uint32_t t = 0; t < nt; ++t) {
        const uint32_t c = mesh.cell_of(t);
        if (c >= f.values.size())
          return Status::Error(path + ": cannot write cell field '" + f.name + "': it has " +
                               std::to_string(f.values.size()) + " values but tet " +
                               std::to_string(t) + " is cut from cell " + std::to_string(c));
        AppendNumber(out, "%.9g", static_cast<double>(f.values[c]));
        out += '\n';
      }
    }
  }
  return WriteFileAtomic(path, out);
}

}  // namespace xmpvo
