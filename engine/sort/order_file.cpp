// SPDX-License-Identifier: Apache-2.0
#include "engine/sort/order_file.h"

#include <bit>
#include <cctype>
#include <cstring>
#include <charconv>
#include <optional>
#include <string_view>

#include "engine/io/file_bytes.h"
#include "engine/io/text_scanner.h"
#include "engine/util/fnv_hash.h"

namespace xmpvo {

namespace {

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::string_view Trim(std::string_view s) {
  while (!s.empty() && IsSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsSpace(s.back())) s.remove_suffix(1);
  return s;
}

// What a line shows in a message: at most 40 characters of it.
std::string Quote(std::string_view s) {
  std::string q(1, '\'');  // appended, not "'" + ...: GCC 12 warns falsely (-Wrestrict) on that
  q += Printable(s);
  q += '\'';
  return q;
}

// Calls emit(i, input index of order_tets[i]) in order, checking that every tet is in
// range and listed once (the first failure names `path`). A bitmap of the tets seen (an
// eighth of a byte array, cache resident); the input index of a tet a few entries ahead is
// fetched early (the order jumps across the mesh; a job writes a million-cell order per
// frame this way).
template <class Emit>
Status ForEachInputIndex(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                         const std::string& path, Emit&& emit) {
  const uint32_t n = mesh.num_tets();
  std::vector<uint64_t> seen((size_t(n) + 63) / 64, 0);
  const uint32_t* tet = order_tets.data();
  const uint32_t* input = mesh.tet_input.data();
  constexpr size_t kAhead = 16;
  for (size_t i = 0; i < order_tets.size(); ++i) {
    if (i + kAhead < order_tets.size() && tet[i + kAhead] < n)
      __builtin_prefetch(&input[tet[i + kAhead]]);
    const uint32_t t = tet[i];
    if (t >= n)
      return Status::Error(path + ": cannot write order: entry " + std::to_string(i) + " is tet " +
                           std::to_string(t) + " but the mesh has " + std::to_string(n) + " tets");
    const uint64_t bit = uint64_t(1) << (t & 63);
    if (seen[t >> 6] & bit)
      return Status::Error(path + ": cannot write order: tet " + std::to_string(t) +
                           " is listed twice (entry " + std::to_string(i) + ")");
    seen[t >> 6] |= bit;
    emit(i, input[t]);
  }
  return Status::Ok();
}

// The input indices of `order_tets`, checked (ForEachInputIndex).
Result<std::vector<uint32_t>> InputIndices(const TetMesh& mesh,
                                           const std::vector<uint32_t>& order_tets,
                                           const std::string& path) {
  std::vector<uint32_t> input(order_tets.size());
  Status st = ForEachInputIndex(mesh, order_tets, path,
                                [&](size_t i, uint32_t v) { input[i] = v; });
  if (!st.ok()) return st;
  return input;
}

// Input index -> tet; kNoCell for degenerate cells (they have no tet).
std::vector<uint32_t> TetOfInput(const TetMesh& mesh) {
  std::vector<uint32_t> tet_of(mesh.input_cells, kNoCell);
  for (uint32_t t = 0; t < mesh.num_tets(); ++t)
    if (mesh.tet_input[t] < mesh.input_cells) tet_of[mesh.tet_input[t]] = t;
  return tet_of;
}

constexpr char kNpyMagic[] = "\x93NUMPY";
constexpr size_t kNpyMagicSize = 6;

// The value of `key` in a .npy header dict (Python literal syntax): the text after
// "'key':" up to the comma or brace that ends it, outside parentheses; trimmed.
std::optional<std::string_view> NpyField(std::string_view header, std::string_view key) {
  std::string quoted(1, '\'');  // appended: GCC 12 warns falsely (-Wrestrict) on "'" + ...
  quoted += key;
  quoted += '\'';
  size_t at = header.find(quoted);
  if (at == std::string_view::npos) return std::nullopt;
  at = header.find(':', at + quoted.size());
  if (at == std::string_view::npos) return std::nullopt;
  size_t end = at + 1;
  int depth = 0;
  for (; end < header.size(); ++end) {
    const char c = header[end];
    if (c == '(') ++depth;
    if (c == ')') --depth;
    if (depth == 0 && (c == ',' || c == '}')) break;
  }
  return Trim(header.substr(at + 1, end - at - 1));
}

}  // namespace

Status WriteOrderFile(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                      const std::string& path) {
  Result<std::vector<uint32_t>> input = InputIndices(mesh, order_tets, path);
  if (!input.ok()) return input.status();
  std::string text =
      "# xmpvo order: cells back to front, by input cell index (0-based)\n# mesh: " + mesh.source +
      " (" + std::to_string(mesh.input_cells) + " input cells)\n";
  if (!mesh.tet_cell.empty())
    text +=
        "# cells are the tets its volume cells were split into on load (as xmpvo convert "
        "writes them); sort --cells-out names their input cells\n";
  text.reserve(text.size() + 8 * order_tets.size());
  char buf[16];
  for (uint32_t c : input.value()) {
    auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), c);
    text.append(buf, end);
    text.push_back('\n');
  }
  return WriteFileAtomic(path, text);
}

Status WriteOrderCellsFile(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                           const std::string& path) {
  std::string text =
      "# xmpvo order, by input volume cell (0-based, file order): line i is the "
      "cell of line i of the order file\n# mesh: " +
      mesh.source + "\n";
  text.reserve(text.size() + 8 * order_tets.size());
  char buf[16];
  for (size_t i = 0; i < order_tets.size(); ++i) {
    const uint32_t t = order_tets[i];
    if (t >= mesh.num_tets())
      return Status::Error(path + ": cannot write cells: entry " + std::to_string(i) + " is tet " +
                           std::to_string(t) + " but the mesh has " +
                           std::to_string(mesh.num_tets()) + " tets");
    auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), mesh.cell_of(t));
    text.append(buf, end);
    text.push_back('\n');
  }
  return WriteFileAtomic(path, text);
}

Result<std::string> OrderNpyBytes(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                                  const std::string& name, uint64_t* fnv1a) {
  std::string header = "{'descr': '<u4', 'fortran_order': False, 'shape': (" +
                       std::to_string(order_tets.size()) + ",), }";
  // Magic, version, length, header and its '\n': a multiple of 64 bytes (NumPy's alignment).
  const size_t unpadded = kNpyMagicSize + 4 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  std::string bytes(kNpyMagic, kNpyMagicSize);
  bytes.push_back(char(1));
  bytes.push_back(char(0));
  bytes.push_back(char(header.size() & 0xff));
  bytes.push_back(char(header.size() >> 8));
  bytes += header;
  const size_t data = bytes.size();
  bytes.resize(data + 4 * order_tets.size());
  // The checks and the little-endian values in one pass straight into the file's bytes
  // (an intermediate array and a byte-by-byte copy cost as much as the checks). With
  // `fnv1a`, the checksum of the bytes in the same loop: its chain of multiplications (one
  // per byte) is latency bound and overlaps the loads of the input indices.
  uint64_t h = fnv1a ? Fnv1a(bytes.data(), data) : 0;
  char* out = bytes.data() + data;
  Status st = ForEachInputIndex(mesh, order_tets, name, [&](size_t i, uint32_t v) {
    if constexpr (std::endian::native == std::endian::little) {
      std::memcpy(out + 4 * i, &v, 4);
    } else {
      for (int b = 0; b < 4; ++b) out[4 * i + b] = char((v >> (8 * b)) & 0xff);
    }
    if (fnv1a) h = Fnv1a(out + 4 * i, 4, h);
  });
  if (!st.ok()) return st;
  if (fnv1a) *fnv1a = h;
  return bytes;
}

Status WriteOrderNpy(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                     const std::string& path) {
  Result<std::string> bytes = OrderNpyBytes(mesh, order_tets, path);
  if (!bytes.ok()) return bytes.status();
  return WriteFileAtomic(path, bytes.value());
}

bool IsNpyPath(const std::string& path) {
  if (path.size() < 4) return false;
  std::string ext = path.substr(path.size() - 4);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".npy";
}

Status WriteOrder(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                  const std::string& path) {
  return IsNpyPath(path) ? WriteOrderNpy(mesh, order_tets, path)
                         : WriteOrderFile(mesh, order_tets, path);
}

Result<std::vector<uint32_t>> ParseOrder(const TetMesh& mesh, const std::string& text,
                                         const std::string& name) {
  const uint32_t cells = mesh.input_cells;
  const std::vector<uint32_t> tet_of = TetOfInput(mesh);
  std::vector<uint32_t> first_line(cells, 0);  // 1-based line of each listed cell, 0 = unseen

  std::vector<uint32_t> order;
  size_t pos = 0;
  uint32_t line = 0;
  while (pos < text.size()) {
    size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    const std::string_view s = Trim(std::string_view(text).substr(pos, eol - pos));
    pos = eol + 1;
    ++line;
    if (s.empty() || s.front() == '#') continue;
    const std::string where = name + ":" + std::to_string(line) + ": ";
    uint64_t v = 0;
    auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec == std::errc::result_out_of_range ||
        (ec == std::errc() && ptr == s.data() + s.size() && v >= cells))
      return Status::Error(where + "cell index " + std::string(s) + " is out of range: the mesh " +
                           mesh.source + " has " + std::to_string(cells) + " cells (indices 0 to " +
                           std::to_string(cells == 0 ? 0 : cells - 1) + ")");
    if (ec != std::errc() || ptr != s.data() + s.size())
      return Status::Error(where +
                           "expected a cell index (a non-negative integer, one per line), found " +
                           Quote(s));
    const uint32_t input = static_cast<uint32_t>(v);
    if (first_line[input] != 0)
      return Status::Error(where + "cell " + std::to_string(input) + " is listed twice (lines " +
                           std::to_string(first_line[input]) + " and " + std::to_string(line) +
                           ")");
    first_line[input] = line;
    if (tet_of[input] != kNoCell) order.push_back(tet_of[input]);  // else degenerate: dropped
  }
  return order;
}

Result<std::vector<uint32_t>> ParseOrderNpy(const TetMesh& mesh, const std::string& bytes,
                                            const std::string& name) {
  auto fail = [&](const std::string& what) {
    return Status::Error(name + ": " + what +
                         " (xmpvo reads .npy orders as written by numpy.save of a 1-D uint32 "
                         "array of input cell indices)");
  };
  if (bytes.size() < kNpyMagicSize + 4 || bytes.compare(0, kNpyMagicSize, kNpyMagic, kNpyMagicSize))
    return fail("not a .npy file: it does not start with the magic \\x93NUMPY");
  const auto byte = [&](size_t i) { return uint32_t(static_cast<unsigned char>(bytes[i])); };
  const uint32_t major = byte(6);
  size_t header_at = 0, header_len = 0;
  if (major == 1) {
    header_at = 10;
    header_len = byte(8) | byte(9) << 8;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) return fail("truncated: the header length at offset 8 is cut off");
    header_at = 12;
    header_len = byte(8) | byte(9) << 8 | byte(10) << 16 | size_t(byte(11)) << 24;
  } else {
    return fail(".npy format version " + std::to_string(major) + "." + std::to_string(byte(7)) +
                " is not supported (1.0, 2.0, 3.0 are)");
  }
  if (bytes.size() < header_at + header_len)
    return fail("truncated: the header (offset " + std::to_string(header_at) + ", " +
                std::to_string(header_len) + " bytes) runs past the end of the file (" +
                std::to_string(bytes.size()) + " bytes)");
  const std::string_view header(bytes.data() + header_at, header_len);
  const std::optional<std::string_view> descr = NpyField(header, "descr");
  const std::optional<std::string_view> fortran = NpyField(header, "fortran_order");
  const std::optional<std::string_view> shape = NpyField(header, "shape");
  if (!descr || !fortran || !shape)
    return fail("the header at offset " + std::to_string(header_at) +
                " lacks 'descr', 'fortran_order' or 'shape'");
  size_t item = 0;
  bool is_signed = false;
  if (*descr == "'<u4'" || *descr == "'|u4'") {
    item = 4;
  } else if (*descr == "'<i4'") {
    item = 4, is_signed = true;
  } else if (*descr == "'<u8'") {
    item = 8;
  } else if (*descr == "'<i8'") {
    item = 8, is_signed = true;
  } else {
    return fail("element type " + std::string(*descr) +
                " is not a little-endian integer ('<u4', '<i4', '<u8' or '<i8')");
  }
  // "(N,)": one dimension.
  std::string_view dims = *shape;
  if (dims.size() < 2 || dims.front() != '(' || dims.back() != ')')
    return fail("shape " + std::string(*shape) + " is not a tuple");
  dims = Trim(dims.substr(1, dims.size() - 2));
  if (!dims.empty() && dims.back() == ',') dims = Trim(dims.substr(0, dims.size() - 1));
  uint64_t count = 0;
  auto [ptr, ec] = std::from_chars(dims.data(), dims.data() + dims.size(), count);
  if (dims.empty() || ec != std::errc() || ptr != dims.data() + dims.size())
    return fail("shape " + std::string(*shape) + " is not one-dimensional, e.g. (1000,)");
  const size_t data_at = header_at + header_len;
  const uint64_t expected = count * item;
  if (bytes.size() - data_at != expected)
    return fail(std::string(bytes.size() - data_at < expected ? "truncated" : "trailing bytes") +
                ": the header promises " + std::to_string(count) + " entries (" +
                std::to_string(expected) + " bytes from offset " + std::to_string(data_at) +
                ") but " + std::to_string(bytes.size() - data_at) + " bytes follow");

  const uint32_t cells = mesh.input_cells;
  const std::vector<uint32_t> tet_of = TetOfInput(mesh);
  std::vector<uint64_t> first_entry(cells, ~uint64_t(0));
  std::vector<uint32_t> order;
  order.reserve(count);
  for (uint64_t i = 0; i < count; ++i) {
    uint64_t u = 0;
    for (size_t b = 0; b < item; ++b) u |= uint64_t(byte(data_at + item * i + b)) << (8 * b);
    const bool negative = is_signed && (u >> (8 * item - 1)) & 1;
    const std::string where =
        "entry " + std::to_string(i) + " (offset " + std::to_string(data_at + item * i) + "): ";
    if (negative || u >= cells)
      return Status::Error(name + ": " + where + "cell index " +
                           (negative ? std::string("is negative") : std::to_string(u)) +
                           " is out of range: the mesh " + mesh.source + " has " +
                           std::to_string(cells) + " cells (indices 0 to " +
                           std::to_string(cells == 0 ? 0 : cells - 1) + ")");
    if (first_entry[u] != ~uint64_t(0))
      return Status::Error(name + ": " + where + "cell " + std::to_string(u) +
                           " is listed twice (entries " + std::to_string(first_entry[u]) + " and " +
                           std::to_string(i) + ")");
    first_entry[u] = i;
    if (tet_of[u] != kNoCell) order.push_back(tet_of[u]);  // else degenerate: dropped
  }
  return order;
}

Result<std::vector<uint32_t>> ReadOrderFile(const TetMesh& mesh, const std::string& path) {
  Result<std::string> bytes = ReadFileBytes(path);
  if (!bytes.ok()) return bytes.status();
  if (bytes->compare(0, kNpyMagicSize, kNpyMagic, kNpyMagicSize) == 0)
    return ParseOrderNpy(mesh, bytes.value(), path);
  return ParseOrder(mesh, bytes.value(), path);
}

}  // namespace xmpvo
