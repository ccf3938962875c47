// SPDX-License-Identifier: Apache-2.0
#include "engine/io/vtu_format.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <new>
#include <pugixml.hpp>
#include <stdexcept>
#include <vector>

#include "engine/io/base64.h"
#include "engine/io/byte_reader.h"
#include "engine/io/parse_error.h"
#include "engine/io/text_scanner.h"
#include "engine/io/value_type.h"
#include "engine/io/vtk_cell_types.h"
#include "engine/io/zlib_inflate.h"
#include "engine/mesh/structured_grid.h"

namespace xmpvo {

namespace {

bool LookupType(std::string_view name, ValueType& t) {
  struct Entry {
    const char* name;
    ValueKind kind;
    int size;
  };
  static constexpr Entry kTypes[] = {
      {"Int8", ValueKind::kInt, 1},      {"UInt8", ValueKind::kUInt, 1},
      {"Int16", ValueKind::kInt, 2},     {"UInt16", ValueKind::kUInt, 2},
      {"Int32", ValueKind::kInt, 4},     {"UInt32", ValueKind::kUInt, 4},
      {"Int64", ValueKind::kInt, 8},     {"UInt64", ValueKind::kUInt, 8},
      {"Float32", ValueKind::kFloat, 4}, {"Float64", ValueKind::kFloat, 8},
  };
  for (const Entry& e : kTypes) {
    if (EqualsNoCase(name, e.name)) {
      t = {e.kind, e.size};
      return true;
    }
  }
  return false;
}

// A non-owning callable reference, empty or bound to a callable that outlives it.
template <class Signature>
class FunctionRef;
template <class R>
class FunctionRef<R()> {
 public:
  FunctionRef() = default;
  template <class F>
  FunctionRef(F& f)  // NOLINT: implicit by design
      : object_(&f), call_([](void* o) -> R { return (*static_cast<F*>(o))(); }) {}
  explicit operator bool() const { return call_ != nullptr; }
  R operator()() const { return call_(object_); }

 private:
  void* object_ = nullptr;
  R (*call_)(void*) = nullptr;
};

// The bytes of a binary DataArray as stored: raw appended bytes, or base64 text that is
// decoded only as far as needed (the header first, then the data it announces).
class Payload {
 public:
  // `decoded` holds the decoded base64 and must outlive the views Prefix() returns.
  Payload(std::string_view data, bool base64, std::string& decoded)
      : data_(data), base64_(base64), decoded_(decoded) {}
  // The first `n` bytes, or fewer where the payload ends. On a bad base64 character,
  // false with `*bad_char` its position in the text.
  bool Prefix(size_t n, std::string_view& out, size_t* bad_char) {
    if (!base64_) {
      out = data_.substr(0, n);
      return true;
    }
    if (decoded_.size() < n && !complete_) {
      decoded_.clear();
      if (!DecodeBase64(data_, n, decoded_, bad_char)) return false;
      complete_ = decoded_.size() < n;
    }
    out = std::string_view(decoded_).substr(0, n);
    return true;
  }
  // An upper bound of the payload's size, to check sizes before asking for them.
  size_t MaxSize() const { return base64_ ? MaxBase64DecodedSize(data_.size()) : data_.size(); }

 private:
  std::string_view data_;
  bool base64_;
  std::string& decoded_;
  bool complete_ = false;
};

struct PieceFields {
  std::vector<ScalarField> fields;
  std::vector<ScalarField> cell_fields;  // the piece's volume cells' values only
};

class VtuParser {
 public:
  VtuParser(std::string_view bytes, const std::string& name) : bytes_(bytes), name_(name) {}
  RawMesh Parse();

 private:
  void LoadXml();
  void ReadPiece(pugi::xml_node piece, size_t index, size_t num_pieces);
  std::array<uint64_t, 3> Extent(pugi::xml_node piece) const;
  template <class T>
  std::vector<T> ReadArray(pugi::xml_node array, uint64_t expected, const std::string& what,
                           bool finite = false);
  // The uncompressed bytes of a binary array, checked to be `expected_bytes`: a view into the
  // file, into `decoded` or into `inflated`. When `direct` is set, compressed data is
  // inflated into the buffer of `expected_bytes` it returns; it is called only after the
  // sizes in the file were checked.
  std::string_view BinaryData(pugi::xml_node array, uint64_t expected_bytes,
                              const std::string& what, std::string& decoded, std::string& inflated,
                              FunctionRef<char*()> direct);
  uint64_t Header(std::string_view bytes, size_t index) const;
  ValueType ArrayType(pugi::xml_node array, const std::string& what) const;
  uint64_t UnsignedAttribute(pugi::xml_node node, const char* attribute, bool required,
                             uint64_t fallback = 0) const;
  int64_t LineOf(ptrdiff_t offset) const;
  [[noreturn]] void Fail(pugi::xml_node node, const std::string& what) const;

  std::string_view bytes_;
  const std::string& name_;
  std::string xml_;  // the XML part when appended data had to be cut off
  pugi::xml_document doc_;
  bool has_appended_ = false, appended_base64_ = false;
  std::string_view appended_;   // after the '_'
  size_t appended_offset_ = 0;  // of `appended_` in the file
  bool swap_ = false;           // the file's byte order differs from this machine's
  size_t header_size_ = 4;
  bool compressed_ = false;
  RawMesh raw_;
  std::vector<PieceFields> piece_fields_;
  uint64_t quadratic_tets_ = 0;
  uint64_t higher_order_cells_ = 0;
  // StructuredGrid (.vts) or RectilinearGrid (.vtr): points from the Piece's Extent, cells
  // split as structured_grid.h says, numbered across Pieces.
  bool structured_ = false, rectilinear_ = false;
  uint64_t grid_cells_ = 0;
};

std::array<uint64_t, 3> VtuParser::Extent(pugi::xml_node piece) const {
  pugi::xml_attribute a = piece.attribute("Extent");
  if (!a) Fail(piece, "<Piece> has no Extent attribute (x0 x1 y0 y1 z0 z1)");
  std::string_view text = a.value();
  int64_t e[6];
  for (int64_t& v : e) {
    while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
    size_t end = text.find_first_of(" \t");
    if (text.empty() || !ParseInt(text.substr(0, end), v))
      Fail(piece, "Extent=\"" + Printable(a.value()) + "\" is not six integers");
    text.remove_prefix(end == std::string_view::npos ? text.size() : end);
  }
  std::array<uint64_t, 3> dims{};
  for (int k = 0; k < 3; ++k) {
    if (e[2 * k + 1] < e[2 * k] || e[2 * k + 1] - e[2 * k] >= int64_t(kNoCell))
      Fail(piece, "Extent=\"" + Printable(a.value()) +
                      "\": each upper bound must be at least "
                      "its lower bound");
    dims[k] = static_cast<uint64_t>(e[2 * k + 1] - e[2 * k] + 1);
  }
  if (dims[0] * dims[1] >= kNoCell || dims[0] * dims[1] * dims[2] >= kNoCell)
    Fail(piece,
         "Extent=\"" + Printable(a.value()) + "\" has more points than 32-bit indices can address");
  return dims;
}

int64_t VtuParser::LineOf(ptrdiff_t offset) const {
  if (offset < 0) return 0;
  size_t end = std::min(static_cast<size_t>(offset), bytes_.size());
  return 1 + std::count(bytes_.begin(), bytes_.begin() + static_cast<ptrdiff_t>(end), '\n');
}

void VtuParser::Fail(pugi::xml_node node, const std::string& what) const {
  int64_t line = node ? LineOf(node.offset_debug()) : 0;
  throw ParseError(name_ + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + what);
}

uint64_t VtuParser::UnsignedAttribute(pugi::xml_node node, const char* attribute, bool required,
                                      uint64_t fallback) const {
  pugi::xml_attribute a = node.attribute(attribute);
  if (!a) {
    if (required)
      Fail(node, std::string("<") + node.name() + "> has no " + attribute + " attribute");
    return fallback;
  }
  int64_t v = 0;
  std::string_view text = a.value();
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  if (!ParseInt(text, v) || v < 0)
    Fail(node, std::string(attribute) + "=\"" + Printable(a.value()) +
                   "\" is not a non-negative integer");
  return static_cast<uint64_t>(v);
}

ValueType VtuParser::ArrayType(pugi::xml_node array, const std::string& what) const {
  ValueType t;
  std::string_view type = array.attribute("type").value();
  if (!LookupType(type, t))
    Fail(array, what + ": unknown type \"" + Printable(type) +
                    "\" (expected Int8..UInt64, Float32 or Float64)");
  return t;
}

uint64_t VtuParser::Header(std::string_view bytes, size_t index) const {
  const char* p = bytes.data() + index * header_size_;
  return header_size_ == 8 ? LoadValue<uint64_t>(p, swap_) : LoadValue<uint32_t>(p, swap_);
}

std::string_view VtuParser::BinaryData(pugi::xml_node array, uint64_t expected_bytes,
                                       const std::string& what, std::string& decoded,
                                       std::string& inflated, FunctionRef<char*()> direct) {
  std::string_view format = array.attribute("format").value();
  std::string_view source;
  bool base64 = true;
  size_t source_offset = 0;  // of `source` in the file, for raw appended data
  if (format == "binary") {
    pugi::xml_node text = array.first_child();
    while (text && text.type() != pugi::node_pcdata && text.type() != pugi::node_cdata)
      text = text.next_sibling();
    source = text ? text.value() : "";
  } else if (format == "appended") {
    if (!has_appended_) Fail(array, what + " is appended but the file has no <AppendedData>");
    uint64_t offset = UnsignedAttribute(array, "offset", true);
    if (offset > appended_.size())
      Fail(array, what + ": offset " + std::to_string(offset) + " is past the end of the " +
                      std::to_string(appended_.size()) +
                      " bytes of appended data (truncated file?)");
    source = appended_.substr(offset);
    base64 = appended_base64_;
    source_offset = appended_offset_ + offset;
  } else {
    Fail(array, what + ": unknown format \"" + Printable(format) +
                    "\" (expected ascii, binary or appended)");
  }
  Payload payload(source, base64, decoded);
  const size_t hs = header_size_;
  auto prefix = [&](uint64_t n, const char* part) {
    std::string_view out;
    size_t bad = 0;
    if (!payload.Prefix(n, out, &bad))
      Fail(array, what + ": invalid base64 character '" + Printable(source.substr(bad, 1)) +
                      "' at position " + std::to_string(bad) + " of the data");
    if (out.size() < n)
      Fail(array, what + ": truncated " + part + ": needs " + std::to_string(n) + " bytes, " +
                      std::to_string(out.size()) + " present");
    return out;
  };
  auto where = [&](uint64_t at) {
    return base64 ? std::string() : " (byte " + std::to_string(source_offset + at) + ")";
  };
  if (!compressed_) {
    uint64_t size = Header(prefix(hs, "header"), 0);
    if (size != expected_bytes)
      Fail(array, what + ": its header says " + std::to_string(size) + " bytes, expected " +
                      std::to_string(expected_bytes) + where(0));
    if (size > payload.MaxSize())  // also keeps hs + size from overflowing
      Fail(array, what + ": truncated data: needs " + std::to_string(size) + " bytes, at most " +
                      std::to_string(payload.MaxSize()) + " present" + where(0));
    return prefix(hs + size, "data").substr(hs);
  }
  // Compressed: nblocks, blocksize, lastblocksize, then nblocks compressed sizes.
  std::string_view h = prefix(3 * hs, "compression header");
  uint64_t nblocks = Header(h, 0), block_size = Header(h, 1), last_size = Header(h, 2);
  if (nblocks > payload.MaxSize() / hs)
    Fail(array, what + ": compression header claims " + std::to_string(nblocks) +
                    " blocks, more than the data can hold" + where(0));
  uint64_t header_bytes = (3 + nblocks) * hs;
  h = prefix(header_bytes, "compression header");
  std::vector<uint64_t> csizes(nblocks);  // copied: the next prefix() call invalidates `h`
  uint64_t total = 0, compressed_total = 0;
  for (uint64_t b = 0; b < nblocks; ++b) {
    uint64_t raw_size = b + 1 < nblocks || last_size == 0 ? block_size : last_size;
    uint64_t csize = csizes[b] = Header(h, 3 + b);
    if (csize > payload.MaxSize() || raw_size > MaxInflatedSize(csize))
      Fail(array, what + ": compression header: block " + std::to_string(b) + " claims " +
                      std::to_string(raw_size) + " bytes from " + std::to_string(csize) +
                      " compressed bytes" + where(0));
    total += raw_size;  // each term is bounded above, so these sums cannot overflow
    compressed_total += csize;
  }
  if (total != expected_bytes)
    Fail(array, what + ": compression header says " + std::to_string(total) + " bytes, expected " +
                    std::to_string(expected_bytes) + where(0));
  std::string_view blocks =
      prefix(header_bytes + compressed_total, "compressed data").substr(header_bytes);
  char* out = nullptr;
  if (direct) {
    out = direct();
  } else {
    inflated.resize(total);
    out = inflated.data();
  }
  uint64_t in_pos = 0, out_pos = 0;
  for (uint64_t b = 0; b < nblocks; ++b) {
    uint64_t raw_size = b + 1 < nblocks || last_size == 0 ? block_size : last_size;
    uint64_t csize = csizes[b];
    std::string why;
    if (!InflateZlib(blocks.substr(in_pos, csize), raw_size, out + out_pos, &why))
      Fail(array, what + ": cannot decompress zlib block " + std::to_string(b + 1) + " of " +
                      std::to_string(nblocks) + where(header_bytes + in_pos) + ": " + why);
    in_pos += csize;
    out_pos += raw_size;
  }
  return std::string_view(out, total);
}

template <class T>
std::vector<T> VtuParser::ReadArray(pugi::xml_node array, uint64_t expected,
                                    const std::string& what, bool finite) {
  constexpr bool kInts = std::is_same_v<T, int64_t>;
  ValueType t = ArrayType(array, what);
  if (kInts && t.kind == ValueKind::kFloat)
    Fail(array, what + " must have an integer type, not " + array.attribute("type").value());
  std::vector<T> out;
  std::string_view format = array.attribute("format").value();
  if (format == "ascii") {
    pugi::xml_node text = array.first_child();
    while (text && text.type() != pugi::node_pcdata && text.type() != pugi::node_cdata)
      text = text.next_sibling();
    std::string_view values = text ? text.value() : "";
    ptrdiff_t offset = text ? text.offset_debug() : array.offset_debug();
    TextScanner sc(values, name_, LineOf(offset), offset < 0 ? 0 : static_cast<size_t>(offset));
    if (expected <= values.size() / 2 + 1) out.reserve(expected);
    const std::string value_what = "a value of " + what;
    while (!sc.AtEnd()) {
      if (out.size() == expected)
        sc.Fail(what + " has more than the expected " + std::to_string(expected) + " values");
      if constexpr (kInts) {
        out.push_back(sc.Int(value_what.c_str()));
      } else {
        out.push_back(finite ? sc.FiniteDouble(value_what.c_str()) : sc.Double(value_what.c_str()));
      }
    }
    if (out.size() != expected)
      Fail(array, what + " has " + std::to_string(out.size()) + " values, expected " +
                      std::to_string(expected));
    return out;
  }
  const uint64_t size = static_cast<uint64_t>(t.size);
  if (expected > std::numeric_limits<uint64_t>::max() / 8)
    Fail(array, what + ": " + std::to_string(expected) + " values is too many");
  // Stored as T in this machine's byte order: no conversion, and compressed data is
  // inflated straight into the result.
  const bool same = !swap_ && t.size == static_cast<int>(sizeof(T)) &&
                    (t.kind == ValueKind::kFloat) == std::is_floating_point_v<T> &&
                    (t.kind != ValueKind::kUInt || !kInts);
  std::string decoded, inflated;
  // Called by BinaryData only after the header's sizes agree with `expected`, so a wrong
  // count in the file cannot make this allocation huge.
  auto into_result = [&]() {
    out.resize(expected);
    return reinterpret_cast<char*>(out.data());
  };
  std::string_view data =
      BinaryData(array, expected * size, what, decoded, inflated,
                 same ? FunctionRef<char*()>(into_result) : FunctionRef<char*()>());
  if (out.empty() && expected > 0) {
    out.resize(expected);
    if (same) {
      std::memcpy(out.data(), data.data(), expected * size);
    } else {
      for (uint64_t i = 0; i < expected; ++i) {
        if constexpr (kInts)
          out[i] = LoadInt(data.data() + i * size, t, swap_);
        else
          out[i] = LoadDouble(data.data() + i * size, t, swap_);
      }
    }
  }
  if constexpr (!kInts) {
    if (finite) {
      for (uint64_t i = 0; i < expected; ++i) {
        if (!std::isfinite(out[i]))
          Fail(array, what + " value " + std::to_string(i) + " (vertex " + std::to_string(i / 3) +
                          ") is not finite (NaN or infinity); fix or remove the vertex");
      }
    }
  }
  return out;
}

void VtuParser::LoadXml() {
  // Raw appended data is not XML: parse only what comes before <AppendedData>.
  std::string_view xml = bytes_;
  size_t tag = bytes_.find("<AppendedData");
  if (tag != std::string_view::npos) {
    size_t tag_end = bytes_.find('>', tag);
    if (tag_end == std::string_view::npos)
      throw ParseError(name_ + ":" + std::to_string(LineOf(static_cast<ptrdiff_t>(tag))) +
                       ": unterminated <AppendedData> tag (truncated file?)");
    std::string element(bytes_.substr(tag, tag_end - tag));
    if (!element.empty() && element.back() == '/') element.pop_back();
    element += "></AppendedData>";
    pugi::xml_document tag_doc;
    if (!tag_doc.load_string(element.c_str()))
      throw ParseError(name_ + ":" + std::to_string(LineOf(static_cast<ptrdiff_t>(tag))) +
                       ": malformed <AppendedData> tag");
    std::string_view encoding = tag_doc.first_child().attribute("encoding").as_string("raw");
    if (encoding == "base64") {
      appended_base64_ = true;
    } else if (encoding != "raw") {
      throw ParseError(name_ + ":" + std::to_string(LineOf(static_cast<ptrdiff_t>(tag))) +
                       ": AppendedData encoding \"" + Printable(encoding) +
                       "\" is not supported (expected raw or base64)");
    }
    size_t underscore = bytes_.find('_', tag_end);
    if (underscore == std::string_view::npos ||
        bytes_.substr(tag_end + 1, underscore - tag_end - 1).find_first_not_of(" \t\r\n") !=
            std::string_view::npos)
      throw ParseError(name_ + ":" + std::to_string(LineOf(static_cast<ptrdiff_t>(tag))) +
                       ": AppendedData must begin with '_' (truncated file?)");
    appended_offset_ = underscore + 1;
    size_t end =
        appended_base64_ ? bytes_.find('<', appended_offset_) : bytes_.rfind("</AppendedData>");
    if (end == std::string_view::npos || end < appended_offset_) end = bytes_.size();
    appended_ = bytes_.substr(appended_offset_, end - appended_offset_);
    has_appended_ = true;
    xml_.assign(bytes_.substr(0, tag));
    xml_ += "</VTKFile>\n";
    xml = xml_;
  }
  // No encoding detection (a garbled file must not turn into UTF-16) and no EOL rewriting,
  // so node offsets are file offsets.
  unsigned flags = pugi::parse_default & ~pugi::parse_eol;
  pugi::xml_parse_result result =
      doc_.load_buffer(xml.data(), xml.size(), flags, pugi::encoding_utf8);
  if (!result)
    throw ParseError(name_ + ":" + std::to_string(LineOf(result.offset)) +
                     ": XML error: " + result.description() + " (truncated or damaged file?)");
}

void VtuParser::ReadPiece(pugi::xml_node piece, size_t index, size_t num_pieces) {
  const std::string in_piece =
      num_pieces > 1 ? " of Piece " + std::to_string(index) : std::string();
  std::array<uint64_t, 3> dims{};
  if (structured_) dims = Extent(piece);
  const uint64_t np =
      structured_ ? dims[0] * dims[1] * dims[2] : UnsignedAttribute(piece, "NumberOfPoints", true);
  const uint64_t nc = structured_ ? 0 : UnsignedAttribute(piece, "NumberOfCells", true);
  const uint64_t base = raw_.num_vertices();
  if (np >= kNoCell - base)
    Fail(piece, std::to_string(base + np) + " points are more than 32-bit indices can address");

  pugi::xml_node points = piece.child("Points").child("DataArray");
  if (rectilinear_) {
    pugi::xml_node coords = piece.child("Coordinates");
    std::vector<double> axis[3];
    int k = 0;
    for (pugi::xml_node a : coords.children("DataArray")) {
      if (k == 3) break;
      axis[k] =
          ReadArray<double>(a, dims[k], std::string("Coordinates DataArray ") + "xyz"[k] + in_piece,
                            /*finite=*/true);
      ++k;
    }
    if (k < 3) Fail(coords ? coords : piece, "<Coordinates> needs three DataArrays (x, y, z)");
    raw_.positions.reserve(raw_.positions.size() + 3 * np);
    for (uint64_t z = 0; z < dims[2]; ++z)
      for (uint64_t y = 0; y < dims[1]; ++y)
        for (uint64_t x = 0; x < dims[0]; ++x)
          raw_.positions.insert(raw_.positions.end(), {axis[0][x], axis[1][y], axis[2][z]});
  } else if (!points) {
    if (np > 0) Fail(piece, "Piece has no <Points><DataArray>");
  } else {
    const std::string what = "Points DataArray" + in_piece;
    uint64_t ncomp = UnsignedAttribute(points, "NumberOfComponents", false, 1);
    if (ncomp != 3) Fail(points, what + " must have NumberOfComponents=\"3\"");
    std::vector<double> xyz = ReadArray<double>(points, 3 * np, what, /*finite=*/true);
    if (raw_.positions.empty())
      raw_.positions = std::move(xyz);
    else
      raw_.positions.insert(raw_.positions.end(), xyz.begin(), xyz.end());
  }

  pugi::xml_node cells = piece.child("Cells");
  pugi::xml_node conn_node, offsets_node, types_node;
  // Per cell of the piece: whether it is a volume cell (its CellData values are kept).
  std::vector<uint8_t> volume_cell;
  for (pugi::xml_node a : cells.children("DataArray")) {
    std::string_view role = a.attribute("Name").value();
    if (role == "connectivity") conn_node = a;
    if (role == "offsets") offsets_node = a;
    if (role == "types") types_node = a;
  }
  if (nc > 0) {
    if (!conn_node || !offsets_node || !types_node)
      Fail(cells ? cells : piece, "Cells needs DataArrays named connectivity, offsets and types");
    std::vector<int64_t> offsets =
        ReadArray<int64_t>(offsets_node, nc, "DataArray 'offsets'" + in_piece);
    for (uint64_t i = 0; i < nc; ++i) {
      if (offsets[i] < (i == 0 ? 0 : offsets[i - 1]))
        Fail(offsets_node, "DataArray 'offsets'" + in_piece + ": value " + std::to_string(i) +
                               " (" + std::to_string(offsets[i]) +
                               ") is negative or smaller than the one before");
    }
    std::vector<int64_t> types = ReadArray<int64_t>(types_node, nc, "DataArray 'types'" + in_piece);
    std::vector<int64_t> conn = ReadArray<int64_t>(
        conn_node, static_cast<uint64_t>(offsets[nc - 1]), "DataArray 'connectivity'" + in_piece);
    size_t tets = 0;
    for (int64_t type : types) tets += IsTet(ClassifyVtkCell(type).shape);
    raw_.tets.reserve(raw_.tets.size() + 4 * tets);
    volume_cell.assign(nc, 0);
    for (uint64_t i = 0; i < nc; ++i) {
      const VtkCellType ct = ClassifyVtkCell(types[i]);
      if (ct.shape == CellShape::kUnknown)
        Fail(types_node, "cell " + std::to_string(i) + in_piece + " has unknown VTK cell type " +
                             std::to_string(types[i]));
      if (!IsSplittable(ct.shape)) {
        CountSkippedVtkCell(types[i], ct.shape, raw_);
        continue;
      }
      volume_cell[i] = 1;
      int64_t begin = i == 0 ? 0 : offsets[i - 1];
      int64_t size = offsets[i] - begin;
      if (std::string e = VtkCellSizeError(ct, types[i], size); !e.empty())
        Fail(types_node, "cell " + std::to_string(i) + in_piece + " " + e);
      const int corners = CornerCount(ct.shape);
      quadratic_tets_ += ct.shape == CellShape::kTet10;
      higher_order_cells_ += ct.shape != CellShape::kTet10 && size != corners;
      uint32_t c[12];
      for (int k = 0; k < corners; ++k) {
        int64_t v = conn[static_cast<size_t>(begin + VtkCornerPoint(ct, k))];
        if (v < 0 || static_cast<uint64_t>(v) >= np)
          Fail(conn_node, "DataArray 'connectivity'" + in_piece + ": cell " + std::to_string(i) +
                              ": vertex index " + std::to_string(v) +
                              " is out of range (the piece has " + std::to_string(np) +
                              " points, numbered from 0)");
        c[k] = static_cast<uint32_t>(base + static_cast<uint64_t>(v));
      }
      raw_.AddCell(ct.shape, c);
    }
  }

  uint64_t piece_cells = nc;
  if (structured_) {
    AddGridBlock(raw_, dims, static_cast<uint32_t>(base), {}, grid_cells_, GridSplit{});
    piece_cells = (dims[0] - 1) * (dims[1] - 1) * (dims[2] - 1);
    grid_cells_ += piece_cells;
    volume_cell.assign(piece_cells, 1);
  }

  PieceFields pf;
  // The scalar arrays of <PointData> or <CellData>: others are noted and skipped. `count`
  // values each; `what` prefixes the array in errors.
  auto scalar_arrays = [&](const char* section, const std::string& kind, uint64_t count,
                           const std::string& what, auto&& keep) {
    size_t kept = 0;
    for (pugi::xml_node a : piece.child(section).children("DataArray")) {
      std::string name = a.attribute("Name").value();
      if (name.empty()) name = kind + "_array_" + std::to_string(kept);
      uint64_t ncomp = UnsignedAttribute(a, "NumberOfComponents", false, 1);
      ValueType t;
      if (ncomp != 1 || !LookupType(a.attribute("type").value(), t)) {
        raw_.notes.push_back("skipped " + kind + " array '" + name + "'" + in_piece + " (" +
                             (ncomp != 1 ? std::to_string(ncomp) + " components"
                                         : std::string("type ") + a.attribute("type").value()) +
                             ")");
        continue;
      }
      keep(name, ReadArray<double>(a, count, what + "DataArray '" + name + "'" + in_piece));
      ++kept;
    }
  };
  scalar_arrays("PointData", "point", np, "", [&](std::string name, std::vector<double> v) {
    ScalarField field{std::move(name), {}};
    field.values.reserve(v.size());
    for (double x : v) field.values.push_back(static_cast<float>(x));
    pf.fields.push_back(std::move(field));
  });
  scalar_arrays("CellData", "cell", piece_cells, "CellData ",
                [&](std::string name, std::vector<double> v) {
                  ScalarField field{std::move(name), {}};
                  for (uint64_t i = 0; i < piece_cells; ++i)
                    if (volume_cell[i]) field.values.push_back(static_cast<float>(v[i]));
                  pf.cell_fields.push_back(std::move(field));
                });
  piece_fields_.push_back(std::move(pf));
}

RawMesh VtuParser::Parse() {
  raw_.source = name_;
  LoadXml();
  pugi::xml_node root = doc_.document_element();
  if (std::string_view(root.name()) != "VTKFile")
    Fail(root, "not a VTK XML file: the root element is <" + Printable(root.name()) +
                   ">, expected <VTKFile>");
  std::string_view type = root.attribute("type").value();
  structured_ = type == "StructuredGrid" || type == "RectilinearGrid";
  rectilinear_ = type == "RectilinearGrid";
  if (type != "UnstructuredGrid" && !structured_)
    Fail(root,
         "VTK XML type \"" + Printable(type) +
             "\" is not supported: UnstructuredGrid (.vtu), StructuredGrid (.vts) and "
             "RectilinearGrid (.vtr) are read" +
             (type == "PUnstructuredGrid" ? "; a .pvtu only lists its pieces, open those .vtu files"
                                          : ""));
  std::string_view order = root.attribute("byte_order").as_string("LittleEndian");
  if (order != "LittleEndian" && order != "BigEndian")
    Fail(root, "byte_order \"" + Printable(order) + "\" is not LittleEndian or BigEndian");
  swap_ = (order == "BigEndian") != (std::endian::native == std::endian::big);
  std::string_view header = root.attribute("header_type").as_string("UInt32");
  if (header == "UInt64") {
    header_size_ = 8;
  } else if (header != "UInt32") {
    Fail(root, "header_type \"" + Printable(header) + "\" is not UInt32 or UInt64");
  }
  std::string_view compressor = root.attribute("compressor").value();
  if (compressor == "vtkZLibDataCompressor") {
    compressed_ = true;
  } else if (!compressor.empty()) {
    Fail(root, "compressor \"" + Printable(compressor) +
                   "\" is not supported (only vtkZLibDataCompressor); re-save the file with zlib "
                   "or no compression");
  }
  const std::string grid_name(type);
  pugi::xml_node grid = root.child(grid_name.c_str());
  if (!grid) Fail(root, "no <" + grid_name + "> element");
  size_t num_pieces = 0;
  for (pugi::xml_node piece : grid.children("Piece")) {
    (void)piece;
    ++num_pieces;
  }
  if (num_pieces == 0) Fail(grid, "<" + grid_name + "> has no <Piece>");
  if (structured_ && num_pieces > 1)
    raw_.notes.push_back("read " + std::to_string(num_pieces) +
                         " Pieces as separate blocks (points on their common faces are not "
                         "merged)");
  size_t index = 0;
  for (pugi::xml_node piece : grid.children("Piece")) ReadPiece(piece, index++, num_pieces);

  // A field becomes a scalar field only if every piece has it.
  for (const bool cell : {false, true}) {
    auto of = [&](const PieceFields& pf) -> const std::vector<ScalarField>& {
      return cell ? pf.cell_fields : pf.fields;
    };
    for (const ScalarField& f : of(piece_fields_[0])) {
      ScalarField merged{f.name, {}};
      bool everywhere = true;
      for (const PieceFields& pf : piece_fields_) {
        auto it = std::find_if(of(pf).begin(), of(pf).end(),
                               [&](const ScalarField& g) { return g.name == f.name; });
        if (it == of(pf).end()) {
          everywhere = false;
          break;
        }
        merged.values.insert(merged.values.end(), it->values.begin(), it->values.end());
      }
      if (everywhere)
        (cell ? raw_.cell_fields : raw_.fields).push_back(std::move(merged));
      else
        raw_.notes.push_back(std::string("skipped ") + (cell ? "cell" : "point") + " array '" +
                             f.name + "': not in every Piece");
    }
  }
  NoteQuadraticVtkTets(quadratic_tets_, raw_);
  NoteHigherOrderVtkCells(higher_order_cells_, raw_);
  return std::move(raw_);
}

}  // namespace

Status CheckVtuHead(std::string_view head, const std::string& name) {
  if (head.substr(0, 3) == "\xEF\xBB\xBF") head.remove_prefix(3);
  const size_t first = head.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos || head[first] == '<') return Status::Ok();
  return Status::Error(name + ": not a VTK XML file: it must start with '<' (<?xml ...?> or "
                              "<VTKFile ...>), found '" +
                       Printable(head.substr(first, 16)) + "'");
}

Result<RawMesh> ParseVtu(std::string_view bytes, const std::string& name) {
  return CatchParseErrors(name,
                          [&]() -> Result<RawMesh> { return VtuParser(bytes, name).Parse(); });
}

}  // namespace xmpvo
