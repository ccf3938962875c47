// SPDX-License-Identifier: Apache-2.0
#include "engine/io/gmsh_format.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "engine/io/byte_reader.h"
#include "engine/io/node_map.h"
#include "engine/io/parse_error.h"
#include "engine/io/text_scanner.h"

namespace xmpvo {

namespace {

constexpr uint32_t kNoIndex = 0xFFFFFFFFu;
// The number of a lower-dimensional element in element_map_: its $ElementData is dropped.
constexpr uint32_t kNotVolume = kNoIndex - 1;

// What xmpvo does with one Gmsh element type.
struct ElementType {
  int nodes;  // 0: variable count (polygons, polyhedra, sub-elements)
  CellShape family;
};

// Node counts and families of Gmsh's element types 1..140 (GmshDefines.h, MSH_*).
ElementType LookupElementType(int64_t type) {
  using F = CellShape;
  static constexpr int kNodes[141] = {
      0,                                                  // 0: unused
      2,   3,   4,   4,   8,   6,   5,   3,    6,   9,    // 1-10
      10,  27,  18,  14,  1,   8,   20,  15,   13,  9,    // 11-20
      10,  12,  15,  15,  21,  4,   5,   6,    20,  35,   // 21-30
      56,  22,  28,  0,   0,   16,  25,  36,   12,  16,   // 31-40
      20,  28,  36,  45,  55,  66,  49,  64,   81,  100,  // 41-50
      121, 18,  21,  24,  27,  30,  24,  28,   32,  36,   // 51-60
      40,  7,   8,   9,   10,  11,  0,   0,    0,   0,    // 61-70
      84,  120, 165, 220, 286, 0,   0,   0,    34,  40,   // 71-80
      46,  52,  58,  1,   1,   1,   1,   1,    1,   40,   // 81-90
      75,  64,  125, 216, 343, 512, 729, 1000, 32,  44,   // 91-100
      56,  68,  80,  92,  104, 126, 196, 288,  405, 550,  // 101-110
      24,  33,  42,  51,  60,  69,  78,  30,   55,  91,   // 111-120
      140, 204, 285, 385, 21,  29,  37,  45,   53,  61,   // 121-130
      69,  1,   0,   0,   0,   0,   16,  0,    0,   4,    // 131-140
  };
  if (type < 1 || type > 140 || (type >= 76 && type <= 78)) return {0, F::kUnknown};
  const int n = kNodes[type];
  auto in = [type](int lo, int hi) { return type >= lo && type <= hi; };
  F f = F::kLowerDim;
  if (type == 4 || in(29, 33) || in(71, 75) || in(79, 83) || type == 137)
    f = F::kTet;
  else if (type == 11)
    f = F::kTet10;
  else if (type == 5 || type == 12 || type == 17 || in(92, 105))
    f = F::kHex;
  else if (type == 6 || type == 13 || type == 18 || type == 90 || type == 91 || in(106, 117))
    f = F::kWedge;
  else if (type == 7 || type == 14 || type == 19 || in(118, 131))
    f = F::kPyramid;
  else if (type == 35 || in(87, 89) || type == 132 || type == 136 || type == 139 || type == 140)
    f = F::kOtherVolume;
  return {n, f};
}

class GmshReader {
 public:
  GmshReader(std::string_view bytes, const std::string& name) : bytes_(bytes), name_(name) {
    raw_.source = name;
  }

  RawMesh Read() {
    TextScanner ts = Text();
    if (ts.AtEnd()) ts.Fail("empty file; expected a Gmsh mesh starting with $MeshFormat");
    std::string_view first = ts.Token("$MeshFormat");
    if (first == "$NOD" || first == "$NOE") FailVersion(ts, "1");
    if (first != "$MeshFormat")
      ts.Fail("not a Gmsh mesh: expected $MeshFormat at the start, found '" + Printable(first) +
              "'");
    ts.SkipLine();
    Sync(ts);
    ReadMeshFormat();
    for (;;) {
      ts = Text();
      if (ts.AtEnd()) break;
      std::string_view token = ts.Token("section");
      if (token.empty() || token[0] != '$')
        FailHere(
            ts, token.size(),
            "expected a section such as $Nodes or $Elements, found '" + Printable(token) + "'");
      std::string section(token.substr(1));
      const int64_t section_line = ts.line();
      ts.SkipLine();
      Sync(ts);
      if (section == "Nodes") {
        if (have_nodes_) FailLine(section_line, "a second $Nodes section; xmpvo reads one");
        if (version_ == 22)
          binary_ ? ReadNodes22Binary() : ReadNodes22Ascii();
        else
          binary_ ? ReadNodes41Binary() : ReadNodes41Ascii();
        have_nodes_ = true;
      } else if (section == "Elements") {
        if (!have_nodes_)
          FailLine(section_line, "$Elements comes before $Nodes; Gmsh writes nodes first");
        if (have_elements_) FailLine(section_line, "a second $Elements section; xmpvo reads one");
        if (version_ == 22)
          binary_ ? ReadElements22Binary() : ReadElements22Ascii();
        else
          binary_ ? ReadElements41Binary() : ReadElements41Ascii();
        have_elements_ = true;
      } else if (section == "NodeData" || section == "ElementData") {
        ReadData(section_line, section == "ElementData");
      } else if (section == "Entities" && version_ == 41 && binary_) {
        // Binary entities cannot be skipped by searching text safely; walk them.
        SkipEntities41Binary();
      } else {
        if (section != "PhysicalNames" && section != "Entities" && section != "PartitionedEntities")
          raw_.notes.push_back("skipped Gmsh section $" + section);
        SkipSection(section, section_line);
      }
    }
    if (!have_nodes_) Fail("no $Nodes section (truncated file?)");
    if (!have_elements_) Fail("no $Elements section (truncated file?)");
    if (tet10_ > 0)
      raw_.notes.push_back("read " + std::to_string(tet10_) +
                           " 10-node tetrahedra as their 4 corners");
    if (higher_order_ > 0)
      raw_.notes.push_back("read " + std::to_string(higher_order_) +
                           " higher-order cells as their corners");
    if (bad_element_tags_ > 0 && !raw_.cell_fields.empty())
      raw_.notes.push_back(std::to_string(bad_element_tags_) +
                           " element tags are negative or repeated; $ElementData naming a "
                           "repeated tag went to its first element");
    return std::move(raw_);
  }

 private:
  // ---- cursor: text and binary views of the same position ----
  TextScanner Text() const { return TextScanner(bytes_.substr(pos_), name_, line_, pos_); }
  void Sync(const TextScanner& ts) {
    pos_ = ts.offset();
    line_ = ts.line();
  }
  ByteReader Binary() const { return ByteReader(bytes_.substr(pos_), name_, pos_); }
  void Sync(const ByteReader& br) {
    size_t end = br.offset();
    line_ += std::count(bytes_.begin() + static_cast<std::ptrdiff_t>(pos_),
                        bytes_.begin() + static_cast<std::ptrdiff_t>(end), '\n');
    pos_ = end;
  }
  [[noreturn]] void Fail(const std::string& what) const { throw ParseError(name_ + ": " + what); }
  [[noreturn]] void FailLine(int64_t line, const std::string& what) const {
    throw ParseError(name_ + ":" + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void FailByte(size_t offset, const std::string& what) const {
    throw ParseError(name_ + ": byte " + std::to_string(offset) + ": " + what);
  }
  // After binary data, line numbers mean little: binary files report the byte offset of
  // the `token_size` bytes just read.
  [[noreturn]] void FailHere(const TextScanner& ts, size_t token_size, const std::string& what) {
    if (binary_) FailByte(ts.offset() - token_size, what);
    ts.Fail(what);
  }
  [[noreturn]] void FailVersion(const TextScanner& ts, const std::string& version) const {
    ts.Fail("MSH version " + version +
            " is not read; xmpvo reads MSH 2.2 and 4.1 (ASCII or binary). Convert with `gmsh " +
            name_ + " -save -format msh22 -o NEW.msh` (or `-format msh41`)");
  }

  // Reads "$EndNAME" (after any whitespace), with a hint when something else is there.
  void ExpectEnd(const char* end, const std::string& hint) {
    TextScanner ts = Text();
    if (ts.AtEnd())
      FailHere(ts, 0, std::string("expected ") + end + ", found end of file (truncated file?)");
    std::string_view token = ts.Token(end);
    if (token != end)
      FailHere(ts, token.size(),
               std::string("expected ") + end + ", found '" + Printable(token) + "'" + hint);
    Sync(ts);
  }

  // Skips a section whose header line was consumed, up to and including its $End line.
  void SkipSection(const std::string& section, int64_t section_line) {
    const std::string end = "\n$End" + section;
    size_t from = pos_ > 0 ? pos_ - 1 : 0;  // an empty section starts right at its $End line
    size_t at = bytes_.find(end, from);
    if (at == std::string_view::npos)
      FailLine(section_line,
               "section $" + section + " has no $End" + section + " (truncated file?)");
    size_t stop = at + end.size();
    line_ += std::count(bytes_.begin() + static_cast<std::ptrdiff_t>(pos_),
                        bytes_.begin() + static_cast<std::ptrdiff_t>(stop), '\n');
    pos_ = stop;
    TextScanner ts = Text();
    ts.SkipLine();
    Sync(ts);
  }

  // Fails unless `count` items of at least `min_bytes` each can fit in what is left.
  uint64_t CheckedCount(uint64_t count, uint64_t min_bytes, const char* what, int64_t line) const {
    uint64_t left = bytes_.size() - pos_;
    if (count > left / min_bytes + 1)
      FailLine(line, "the header declares " + std::to_string(count) + " " + what +
                         ", more than the rest of the file can hold (truncated or corrupt file?)");
    if (count >= kNoIndex) FailLine(line, std::string("too many ") + what + " for 32-bit indices");
    return count;
  }
  uint64_t CheckedBinaryCount(const ByteReader& br, uint64_t count, uint64_t bytes_each,
                              const char* what) const {
    if (bytes_each > 0 && count > br.remaining() / bytes_each)
      br.Fail("truncated: " + std::to_string(count) + " " + what + " need " +
              std::to_string(bytes_each) + " bytes each, " + std::to_string(br.remaining()) +
              " bytes left");
    if (count >= kNoIndex) br.Fail(std::string("too many ") + what + " for 32-bit indices");
    return count;
  }

  // ---- $MeshFormat ----
  void ReadMeshFormat() {
    TextScanner ts = Text();
    std::string_view version = ts.Token("MSH version");
    if (version == "2" || version == "2.0" || version == "2.1" || version == "2.2") {
      version_ = 22;
    } else if (version == "4.1") {
      version_ = 41;
    } else {
      double v = 0;
      if (!ParseDouble(version, v))
        ts.Fail("expected the MSH version number after $MeshFormat, found '" + Printable(version) +
                "'");
      FailVersion(ts, Printable(version));
    }
    int64_t file_type = ts.Int("file type (0 ASCII, 1 binary)");
    if (file_type != 0 && file_type != 1)
      ts.Fail("file type is " + std::to_string(file_type) + "; expected 0 (ASCII) or 1 (binary)");
    binary_ = file_type == 1;
    int64_t data_size = ts.Int("data size");
    if (version_ == 22 && binary_ && data_size != 8)
      ts.Fail("binary MSH 2.2 with data size " + std::to_string(data_size) +
              " is not read; only 8-byte doubles are");
    if (version_ == 41 && binary_) {
      if (data_size != 4 && data_size != 8)
        ts.Fail("data size (the size of size_t) is " + std::to_string(data_size) +
                "; expected 4 or 8");
      size_t_bytes_ = static_cast<int>(data_size);
    }
    ts.SkipLine();
    Sync(ts);
    if (binary_) {
      ByteReader br = Binary();
      const size_t at = br.offset();
      uint32_t one = br.Read<uint32_t>(false, "endianness marker");
      if (one == 1) {
        big_endian_ = false;
      } else if (ByteReader::ByteSwap(one) == 1) {
        big_endian_ = true;
      } else {
        FailByte(at, "the binary endianness marker is " + std::to_string(one) +
                         ", expected the integer 1 (corrupt file, or saved in text mode?)");
      }
      Sync(br);
    }
    ExpectEnd("$EndMeshFormat", "");
  }

  // ---- binary helpers ----
  int32_t ReadInt(ByteReader& br, const char* what) { return br.Read<int32_t>(big_endian_, what); }
  uint64_t ReadSize(ByteReader& br, const char* what) {
    if (size_t_bytes_ == 4) return br.Read<uint32_t>(big_endian_, what);
    return br.Read<uint64_t>(big_endian_, what);
  }
  double ReadCoordinate(ByteReader& br, const char* what) {
    const size_t at = br.offset();
    double v = br.Read<double>(big_endian_, what);
    if (!std::isfinite(v))
      FailByte(at,
               std::string(what) + " is not finite (NaN or infinity); fix or remove the vertex");
    return v;
  }

  void AddNode(uint64_t tag, uint32_t index, const TextScanner* ts, size_t offset) {
    if (!node_map_.Insert(tag, index)) {
      std::string what = "node tag " + std::to_string(tag) + " is defined twice";
      if (ts) ts->Fail(what);
      FailByte(offset, what);
    }
  }
  uint32_t TextNode(TextScanner& ts, bool size_t_tags, int64_t element) {
    int64_t tag = size_t_tags ? static_cast<int64_t>(ts.Unsigned("node tag")) : ts.Int("node tag");
    uint32_t index = tag < 0 ? kNoIndex : node_map_.Find(static_cast<uint64_t>(tag));
    if (index == kNoIndex)
      ts.Fail("element " + std::to_string(element) + " uses node tag " + std::to_string(tag) +
              ", which $Nodes does not define");
    return index;
  }
  uint32_t BinaryNode(ByteReader& br, bool size_t_tags, int64_t element) {
    const size_t at = br.offset();
    int64_t tag =
        size_t_tags ? static_cast<int64_t>(ReadSize(br, "node tag")) : ReadInt(br, "node tag");
    uint32_t index = tag < 0 ? kNoIndex : node_map_.Find(static_cast<uint64_t>(tag));
    if (index == kNoIndex)
      FailByte(at, "element " + std::to_string(element) + " uses node tag " + std::to_string(tag) +
                       ", which $Nodes does not define");
    return index;
  }

  // ---- MSH 2.2 ----
  void ReadNodes22Ascii() {
    TextScanner ts = Text();
    uint64_t n = CheckedCount(ts.Unsigned("number of nodes"), 8, "nodes", ts.line());
    node_map_.Init(n);
    raw_.positions.reserve(3 * n);
    for (uint64_t i = 0; i < n; ++i) {
      int64_t tag = ts.Int("node tag");
      if (tag < 0) ts.Fail("node tag " + std::to_string(tag) + " is negative");
      AddNode(static_cast<uint64_t>(tag), static_cast<uint32_t>(i), &ts, 0);
      raw_.positions.push_back(ts.FiniteDouble("x coordinate"));
      raw_.positions.push_back(ts.FiniteDouble("y coordinate"));
      raw_.positions.push_back(ts.FiniteDouble("z coordinate"));
    }
    Sync(ts);
    ExpectEnd("$EndNodes", " (more nodes than the count " + std::to_string(n) + " in the header?)");
  }

  void ReadNodes22Binary() {
    TextScanner ts = Text();
    uint64_t n = ts.Unsigned("number of nodes");
    ts.SkipLine();
    Sync(ts);
    ByteReader br = Binary();
    CheckedBinaryCount(br, n, 28, "nodes");
    node_map_.Init(n);
    raw_.positions.reserve(3 * n);
    for (uint64_t i = 0; i < n; ++i) {
      const size_t at = br.offset();
      int32_t tag = ReadInt(br, "node tag");
      if (tag < 0) FailByte(at, "node tag " + std::to_string(tag) + " is negative");
      AddNode(static_cast<uint64_t>(tag), static_cast<uint32_t>(i), nullptr, at);
      raw_.positions.push_back(ReadCoordinate(br, "x coordinate"));
      raw_.positions.push_back(ReadCoordinate(br, "y coordinate"));
      raw_.positions.push_back(ReadCoordinate(br, "z coordinate"));
    }
    Sync(br);
    ExpectEnd("$EndNodes", "");
  }

  void ReadElements22Ascii() {
    TextScanner ts = Text();
    uint64_t n = CheckedCount(ts.Unsigned("number of elements"), 8, "elements", ts.line());
    raw_.tets.reserve(4 * std::min<uint64_t>(n, (bytes_.size() - pos_) / 14 + 1));
    for (uint64_t i = 0; i < n; ++i) {
      const int64_t element = ts.Int("element number");
      int64_t type = ts.Int("element type");
      ElementType et = LookupElementType(type);
      if (et.family == CellShape::kUnknown)
        ts.Fail("unknown Gmsh element type " + std::to_string(type));
      uint64_t ntags = ts.Unsigned("number of tags");
      if (IsSplittable(et.family)) {
        for (uint64_t t = 0; t < ntags; ++t) ts.Token("element tag");
        AddVolume(et, element, [&] { return TextNode(ts, false, element); });
      } else {
        raw_.CountSkipped(et.family);
        MapElement(element, kNotVolume);
        ts.SkipLine();
      }
    }
    Sync(ts);
    ExpectEnd("$EndElements",
              " (more elements than the count " + std::to_string(n) + " in the header?)");
  }

  void ReadElements22Binary() {
    TextScanner ts = Text();
    uint64_t n = ts.Unsigned("number of elements");
    ts.SkipLine();
    Sync(ts);
    ByteReader br = Binary();
    CheckedBinaryCount(br, n, 12, "elements");
    raw_.tets.reserve(4 * n);
    uint64_t done = 0;
    while (done < n) {
      const size_t at = br.offset();
      int32_t type = ReadInt(br, "element type");
      int32_t count = ReadInt(br, "element count");
      int32_t ntags = ReadInt(br, "number of tags");
      ElementType et = LookupElementType(type);
      if (et.family == CellShape::kUnknown)
        FailByte(at, "unknown Gmsh element type " + std::to_string(type));
      if (et.nodes == 0)
        FailByte(at, "element type " + std::to_string(type) +
                         " has a variable node count, which binary MSH 2.2 cannot give; save "
                         "the mesh as ASCII");
      if (count <= 0 || static_cast<uint64_t>(count) > n - done)
        FailByte(at, "element block of " + std::to_string(count) + " elements, but " +
                         std::to_string(n - done) + " of the header's " + std::to_string(n) +
                         " remain");
      if (ntags < 0) FailByte(at, "negative number of tags " + std::to_string(ntags));
      const uint64_t ints_each = 1 + static_cast<uint64_t>(ntags) + static_cast<uint64_t>(et.nodes);
      CheckedBinaryCount(br, static_cast<uint64_t>(count), 4 * ints_each, "elements");
      const bool volume = IsSplittable(et.family);
      for (int32_t e = 0; e < count; ++e) {
        if (!volume) {
          MapElement(ReadInt(br, "element number"), kNotVolume);
          br.Skip(4 * (ints_each - 1), "element");
          raw_.CountSkipped(et.family);
          continue;
        }
        const int32_t element = ReadInt(br, "element number");
        br.Skip(4 * static_cast<uint64_t>(ntags), "element tags");
        AddVolume(et, element, [&] { return BinaryNode(br, false, element); });
      }
      done += static_cast<uint64_t>(count);
    }
    Sync(br);
    ExpectEnd("$EndElements", "");
  }

  // ---- MSH 4.1 ----
  void ReadNodes41Ascii() {
    TextScanner ts = Text();
    const int64_t header_line = ts.line();
    uint64_t blocks = ts.Unsigned("number of entity blocks");
    uint64_t n = CheckedCount(ts.Unsigned("number of nodes"), 8, "nodes", header_line);
    ts.Unsigned("minimum node tag");
    ts.Unsigned("maximum node tag");
    node_map_.Init(n);
    raw_.positions.reserve(3 * n);
    uint64_t added = 0;
    for (uint64_t b = 0; b < blocks; ++b) {
      int64_t dim = ts.Int("entity dimension");
      ts.Int("entity tag");
      int64_t parametric = ts.Int("parametric flag");
      uint64_t count = ts.Unsigned("number of nodes in the block");
      if (dim < 0 || dim > 3) ts.Fail("entity dimension " + std::to_string(dim) + " is not 0..3");
      if (count > n - added)
        ts.Fail("node block of " + std::to_string(count) + " nodes, but only " +
                std::to_string(n - added) + " of the header's " + std::to_string(n) + " remain");
      for (uint64_t j = 0; j < count; ++j)
        AddNode(ts.Unsigned("node tag"), static_cast<uint32_t>(added + j), &ts, 0);
      const int64_t extra = parametric ? dim : 0;
      for (uint64_t j = 0; j < count; ++j) {
        raw_.positions.push_back(ts.FiniteDouble("x coordinate"));
        raw_.positions.push_back(ts.FiniteDouble("y coordinate"));
        raw_.positions.push_back(ts.FiniteDouble("z coordinate"));
        for (int64_t k = 0; k < extra; ++k) ts.Double("parametric coordinate");
      }
      added += count;
    }
    if (added != n)
      ts.Fail("the node blocks hold " + std::to_string(added) + " nodes, the header says " +
              std::to_string(n));
    Sync(ts);
    ExpectEnd("$EndNodes", " (more node blocks than the header's count?)");
  }

  void ReadNodes41Binary() {
    ByteReader br = Binary();
    uint64_t blocks = ReadSize(br, "number of entity blocks");
    uint64_t n = ReadSize(br, "number of nodes");
    ReadSize(br, "minimum node tag");
    ReadSize(br, "maximum node tag");
    CheckedBinaryCount(br, n, size_t_bytes_ + 24, "nodes");
    node_map_.Init(n);
    raw_.positions.reserve(3 * n);
    uint64_t added = 0;
    for (uint64_t b = 0; b < blocks; ++b) {
      const size_t at = br.offset();
      int32_t dim = ReadInt(br, "entity dimension");
      ReadInt(br, "entity tag");
      int32_t parametric = ReadInt(br, "parametric flag");
      uint64_t count = ReadSize(br, "number of nodes in the block");
      if (dim < 0 || dim > 3)
        FailByte(at, "entity dimension " + std::to_string(dim) + " is not 0..3");
      if (count > n - added)
        FailByte(at, "node block of " + std::to_string(count) + " nodes, but only " +
                         std::to_string(n - added) + " of the header's " + std::to_string(n) +
                         " remain");
      const int32_t extra = parametric ? dim : 0;
      CheckedBinaryCount(br, count, size_t_bytes_ + 24 + 8 * static_cast<uint64_t>(extra), "nodes");
      for (uint64_t j = 0; j < count; ++j) {
        const size_t tag_at = br.offset();
        AddNode(ReadSize(br, "node tag"), static_cast<uint32_t>(added + j), nullptr, tag_at);
      }
      for (uint64_t j = 0; j < count; ++j) {
        raw_.positions.push_back(ReadCoordinate(br, "x coordinate"));
        raw_.positions.push_back(ReadCoordinate(br, "y coordinate"));
        raw_.positions.push_back(ReadCoordinate(br, "z coordinate"));
        br.Skip(8 * static_cast<size_t>(extra), "parametric coordinates");
      }
      added += count;
    }
    if (added != n)
      br.Fail("the node blocks hold " + std::to_string(added) + " nodes, the header says " +
              std::to_string(n));
    Sync(br);
    ExpectEnd("$EndNodes", "");
  }

  void ReadElements41Ascii() {
    TextScanner ts = Text();
    const int64_t header_line = ts.line();
    uint64_t blocks = ts.Unsigned("number of entity blocks");
    uint64_t n = CheckedCount(ts.Unsigned("number of elements"), 4, "elements", header_line);
    ts.Unsigned("minimum element tag");
    ts.Unsigned("maximum element tag");
    raw_.tets.reserve(4 * std::min<uint64_t>(n, (bytes_.size() - pos_) / 10 + 1));
    uint64_t done = 0;
    for (uint64_t b = 0; b < blocks; ++b) {
      ts.Int("entity dimension");
      ts.Int("entity tag");
      int64_t type = ts.Int("element type");
      uint64_t count = ts.Unsigned("number of elements in the block");
      ElementType et = LookupElementType(type);
      if (et.family == CellShape::kUnknown)
        ts.Fail("unknown Gmsh element type " + std::to_string(type));
      if (count > n - done)
        ts.Fail("element block of " + std::to_string(count) + " elements, but only " +
                std::to_string(n - done) + " of the header's " + std::to_string(n) + " remain");
      const bool volume = IsSplittable(et.family);
      for (uint64_t e = 0; e < count; ++e) {
        const int64_t element = static_cast<int64_t>(ts.Unsigned("element tag"));
        if (volume) {
          AddVolume(et, element, [&] { return TextNode(ts, true, element); });
        } else {
          raw_.CountSkipped(et.family);
          MapElement(element, kNotVolume);
          ts.SkipLine();
        }
      }
      done += count;
    }
    if (done != n)
      ts.Fail("the element blocks hold " + std::to_string(done) + " elements, the header says " +
              std::to_string(n));
    Sync(ts);
    ExpectEnd("$EndElements", " (more element blocks than the header's count?)");
  }

  void ReadElements41Binary() {
    ByteReader br = Binary();
    uint64_t blocks = ReadSize(br, "number of entity blocks");
    uint64_t n = ReadSize(br, "number of elements");
    ReadSize(br, "minimum element tag");
    ReadSize(br, "maximum element tag");
    CheckedBinaryCount(br, n, 2 * static_cast<uint64_t>(size_t_bytes_), "elements");
    raw_.tets.reserve(4 * n);
    uint64_t done = 0;
    for (uint64_t b = 0; b < blocks; ++b) {
      const size_t at = br.offset();
      ReadInt(br, "entity dimension");
      ReadInt(br, "entity tag");
      int32_t type = ReadInt(br, "element type");
      uint64_t count = ReadSize(br, "number of elements in the block");
      ElementType et = LookupElementType(type);
      if (et.family == CellShape::kUnknown)
        FailByte(at, "unknown Gmsh element type " + std::to_string(type));
      if (et.nodes == 0)
        FailByte(at, "element type " + std::to_string(type) +
                         " has a variable node count, which binary MSH cannot give; save the "
                         "mesh as ASCII");
      if (count > n - done)
        FailByte(at, "element block of " + std::to_string(count) + " elements, but only " +
                         std::to_string(n - done) + " of the header's " + std::to_string(n) +
                         " remain");
      const uint64_t bytes_each = static_cast<uint64_t>(size_t_bytes_) * (1 + et.nodes);
      CheckedBinaryCount(br, count, bytes_each, "elements");
      const bool volume = IsSplittable(et.family);
      for (uint64_t e = 0; e < count; ++e) {
        if (!volume) {
          MapElement(static_cast<int64_t>(ReadSize(br, "element tag")), kNotVolume);
          br.Skip(bytes_each - static_cast<uint64_t>(size_t_bytes_), "element");
          raw_.CountSkipped(et.family);
          continue;
        }
        const int64_t element = static_cast<int64_t>(ReadSize(br, "element tag"));
        AddVolume(et, element, [&] { return BinaryNode(br, true, element); });
      }
      done += count;
    }
    if (done != n)
      br.Fail("the element blocks hold " + std::to_string(done) + " elements, the header says " +
              std::to_string(n));
    Sync(br);
    ExpectEnd("$EndElements", "");
  }

  void SkipEntities41Binary() {
    ByteReader br = Binary();
    uint64_t counts[4];
    for (uint64_t& c : counts) c = ReadSize(br, "number of entities");
    auto skip_ints = [&](uint64_t count, const char* what) {
      if (count > br.remaining() / 4) br.Fail(std::string("truncated: ") + what);
      br.Skip(4 * count, what);
    };
    for (int dim = 0; dim < 4; ++dim) {
      for (uint64_t i = 0; i < counts[dim]; ++i) {
        br.Skip(4 + (dim == 0 ? 3 : 6) * 8, "entity tag and bounding box");
        skip_ints(ReadSize(br, "number of physical tags"), "physical tags");
        if (dim > 0) skip_ints(ReadSize(br, "number of bounding entities"), "bounding entities");
      }
    }
    Sync(br);
    ExpectEnd("$EndEntities", "");
  }

  // ---- $NodeData / $ElementData: 1-component data becomes a field (a point field, or a cell
  // field of the volume elements) named after its first string tag ----
  void ReadData(int64_t section_line, bool elements) {
    const std::string section = elements ? "ElementData" : "NodeData";
    const std::string item = elements ? "element" : "node";
    std::vector<ScalarField>& fields = elements ? raw_.cell_fields : raw_.fields;
    const uint64_t size = elements ? volume_cells_ : raw_.num_vertices();
    TextScanner ts = Text();
    uint64_t nstrings = ts.Unsigned("number of string tags");
    std::string field_name;
    for (uint64_t i = 0; i < nstrings; ++i) {
      if (ts.AtEnd()) ts.Fail("expected a string tag, found end of file (truncated file?)");
      std::string_view s = ts.RestOfLine();
      while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
      if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
      if (i == 0) field_name = std::string(s);
    }
    uint64_t nreals = ts.Unsigned("number of real tags");
    for (uint64_t i = 0; i < nreals; ++i) ts.Double("real tag");
    uint64_t nints = ts.Unsigned("number of integer tags");
    int64_t ints[3] = {0, 0, 0};
    for (uint64_t i = 0; i < nints; ++i) {
      int64_t v = ts.Int("integer tag");
      if (i < 3) ints[i] = v;
    }
    if (nints < 3)
      ts.Fail("$" + section + " has " + std::to_string(nints) +
              " integer tags; it needs 3 (time step, components, number of " + item + "s)");
    if (field_name.empty()) field_name = item + "_data_" + std::to_string(fields.size());
    const int64_t components = ints[1];
    const int64_t count = ints[2];
    std::string skip_reason;
    if (!have_nodes_ || (elements && !have_elements_))
      skip_reason = elements ? "it comes before $Elements" : "it comes before $Nodes";
    else if (components != 1)
      skip_reason = "it has " + std::to_string(components) + " components; only scalars are read";
    else
      for (const ScalarField& f : fields)
        if (f.name == field_name)
          skip_reason = "time step " + std::to_string(ints[0]) + " skipped; the first is read";
    if (count < 0)
      ts.Fail("negative " + item + " count " + std::to_string(count) + " in $" + section);
    if (!skip_reason.empty()) {
      raw_.notes.push_back("skipped Gmsh " + item + " data '" + field_name + "': " + skip_reason);
      Sync(ts);
      SkipSection(section, section_line);
      return;
    }
    ScalarField field;
    field.name = field_name;
    field.values.assign(size, 0.0f);
    std::vector<bool> seen(size, false);
    uint64_t given = 0;
    auto store = [&](uint32_t index, double v) {
      if (index == kNotVolume) return;  // a lower-dimensional element's value
      field.values[index] = static_cast<float>(v);
      if (!seen[index]) seen[index] = true, ++given;
    };
    auto find = [&](int64_t tag) {
      if (tag < 0) return kNoIndex;
      return (elements ? element_map_ : node_map_).Find(static_cast<uint64_t>(tag));
    };
    const std::string defined_by = elements ? "$Elements" : "$Nodes";
    if (!binary_) {
      for (int64_t i = 0; i < count; ++i) {
        int64_t tag = ts.Int((item + " tag").c_str());
        uint32_t index = find(tag);
        if (index == kNoIndex)
          ts.Fail("$" + section + " '" + field_name + "' names " + item + " tag " +
                  std::to_string(tag) + ", which " + defined_by + " does not define");
        store(index, ts.Double((item + " value").c_str()));
      }
      Sync(ts);
    } else {
      ts.SkipLine();
      Sync(ts);
      ByteReader br = Binary();
      CheckedBinaryCount(br, static_cast<uint64_t>(count), 12, (item + " values").c_str());
      for (int64_t i = 0; i < count; ++i) {
        const size_t at = br.offset();
        int32_t tag = ReadInt(br, (item + " tag").c_str());
        uint32_t index = find(tag);
        if (index == kNoIndex)
          FailByte(at, "$" + section + " '" + field_name + "' names " + item + " tag " +
                           std::to_string(tag) + ", which " + defined_by + " does not define");
        store(index, br.Read<double>(big_endian_, (item + " value").c_str()));
      }
      Sync(br);
    }
    if (given < size)
      raw_.notes.push_back("Gmsh " + item + " data '" + field_name + "' gives values for " +
                           std::to_string(given) + " of " + std::to_string(size) + " " +
                           (elements ? "volume elements" : "nodes") + "; the others are 0");
    fields.push_back(std::move(field));
    ExpectEnd(("$End" + section).c_str(),
              " (more values than the " + item + " count in the header?)");
  }

  std::string_view bytes_;
  std::string name_;
  size_t pos_ = 0;
  int64_t line_ = 1;
  int version_ = 0;  // 22 or 41
  bool binary_ = false;
  bool big_endian_ = false;
  int size_t_bytes_ = 8;
  bool have_nodes_ = false;
  bool have_elements_ = false;
  uint64_t tet10_ = 0;
  uint64_t higher_order_ = 0;

  // Reads the element's et.nodes node ids and adds the cell by its corners (which Gmsh,
  // like VTK, lists first).
  template <class Node>
  void AddVolume(const ElementType& et, int64_t element, Node node) {
    MapElement(element, volume_cells_++);
    uint32_t c[12];
    const int corners = CornerCount(et.family);
    for (int k = 0; k < et.nodes; ++k) {
      const uint32_t v = node();
      if (k < corners) c[k] = v;
    }
    if (et.family == CellShape::kTet10)
      ++tet10_;
    else if (et.nodes != corners)
      ++higher_order_;
    raw_.AddCell(et.family, c);
  }
  // Element tags to volume cell numbers (kNotVolume for lower-dimensional elements), for
  // $ElementData; a tag given twice keeps its first element (counted for a note).
  void MapElement(int64_t element, uint32_t index) {
    if (element_map_empty_) element_map_.Init(bytes_.size() / 8), element_map_empty_ = false;
    if (element < 0 || !element_map_.Insert(static_cast<uint64_t>(element), index))
      ++bad_element_tags_;
  }
  NodeMap node_map_;
  NodeMap element_map_;
  bool element_map_empty_ = true;
  uint32_t volume_cells_ = 0;
  uint64_t bad_element_tags_ = 0;
  RawMesh raw_;
};

}  // namespace

Status CheckGmshHead(std::string_view head, const std::string& name) {
  const std::string_view first = FirstHeadToken(head, false);
  if (first.empty() || first == "$MeshFormat") return Status::Ok();  // the parser says more
  return Status::Error(name + ":1: not a Gmsh mesh: expected $MeshFormat at the start, found '" +
                       Printable(first) + "'");
}

Result<RawMesh> ParseGmsh(std::string_view bytes, const std::string& name) {
  return CatchParseErrors(name,
                          [&]() -> Result<RawMesh> { return GmshReader(bytes, name).Read(); });
}

}  // namespace xmpvo
