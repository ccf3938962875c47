#include "engine/sort/order_file.h"

#include <charconv>
#include <string_view>

#include "engine/io/file_bytes.h"
#include "engine/io/text_scanner.h"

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

}  // namespace

Status WriteOrderFile(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                      const std::string& path) {
  const uint32_t n = mesh.num_tets();
  std::vector<uint8_t> seen(n, 0);
  std::string text =
      "# xmpvo order: cells back to front, by input cell index (0-based)\n# mesh: " + mesh.source +
      " (" + std::to_string(mesh.input_cells) + " input cells)\n";
  if (!mesh.tet_cell.empty())
    text +=
        "# cells are the tets its volume cells were split into on load (as xmpvo convert "
        "writes them); sort --cells-out names their input cells\n";
  text.reserve(text.size() + 8 * order_tets.size());
  char buf[16];
  for (size_t i = 0; i < order_tets.size(); ++i) {
    const uint32_t t = order_tets[i];
    if (t >= n)
      return Status::Error(path + ": cannot write order: entry " + std::to_string(i) + " is tet " +
                           std::to_string(t) + " but the mesh has " + std::to_string(n) + " tets");
    if (seen[t])
      return Status::Error(path + ": cannot write order: tet " + std::to_string(t) +
                           " is listed twice (entry " + std::to_string(i) + ")");
    seen[t] = 1;
    auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), mesh.tet_input[t]);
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

Result<std::vector<uint32_t>> ParseOrder(const TetMesh& mesh, const std::string& text,
                                         const std::string& name) {
  // Input index -> tet; kNoCell for degenerate cells (they have no tet).
  const uint32_t cells = mesh.input_cells;
  std::vector<uint32_t> tet_of(cells, kNoCell);
  for (uint32_t t = 0; t < mesh.num_tets(); ++t)
    if (mesh.tet_input[t] < cells) tet_of[mesh.tet_input[t]] = t;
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

Result<std::vector<uint32_t>> ReadOrderFile(const TetMesh& mesh, const std::string& path) {
  Result<std::string> bytes = ReadFileBytes(path);
  if (!bytes.ok()) return bytes.status();
  return ParseOrder(mesh, bytes.value(), path);
}

}  // namespace xmpvo
