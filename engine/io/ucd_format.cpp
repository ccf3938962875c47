// SPDX-License-Identifier: Apache-2.0
#include "engine/io/ucd_format.h"

#include <algorithm>
#include <cstdint>
#include <new>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "engine/io/node_map.h"
#include "engine/io/parse_error.h"
#include "engine/io/text_scanner.h"

namespace xmpvo {

namespace {

constexpr uint32_t kNoIndex = 0xFFFFFFFFu;
// A lower-dimensional cell's number for cell data: its values are read and dropped.
constexpr uint32_t kNotVolume = kNoIndex - 1;

struct CellType {
  const char* name;
  CellShape kind;
  int nodes;
};

constexpr CellType kCellTypes[] = {
    {"pt", CellShape::kLowerDim, 1},  {"line", CellShape::kLowerDim, 2},
    {"tri", CellShape::kLowerDim, 3}, {"quad", CellShape::kLowerDim, 4},
    {"tet", CellShape::kTet, 4},      {"pyr", CellShape::kPyramid, 5},
    {"prism", CellShape::kWedge, 6},  {"hex", CellShape::kHex, 8},
};

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

// Blanks out whole-line '#' comments, keeping every byte offset and line number.
std::string WithoutComments(std::string_view bytes) {
  std::string text(bytes);
  bool line_start = true;
  for (size_t i = 0; i < text.size(); ++i) {
    char c = text[i];
    if (c == '\n') {
      line_start = true;
    } else if (line_start && c == '#') {
      while (i < text.size() && text[i] != '\n') text[i++] = ' ';
      --i;
    } else if (c != ' ' && c != '\t' && c != '\r') {
      line_start = false;
    }
  }
  return text;
}

RawMesh ReadUcd(std::string_view bytes, const std::string& name) {
  if (bytes.substr(0, 4096).find('\0') != std::string_view::npos)
    throw ParseError(name + ": looks binary; only the ASCII form of AVS UCD is read");
  const std::string text = WithoutComments(bytes);
  TextScanner ts(text, name);
  if (ts.AtEnd())
    ts.Fail("empty file; expected the AVS UCD header 'nodes cells node_data cell_data model_data'");

  RawMesh raw;
  raw.source = name;
  const uint64_t nnodes = ts.Unsigned("number of nodes");
  const uint64_t ncells = ts.Unsigned("number of cells");
  const uint64_t nnode_data = ts.Unsigned("number of node data values");
  const uint64_t ncell_data = ts.Unsigned("number of cell data values");
  ts.Unsigned("number of model data values");
  // Each node line needs at least "1 0 0 0\n", each cell line "1 1 pt 1\n".
  const uint64_t left = text.size() - ts.pos();
  if (nnodes > left / 8 + 1 || ncells > left / 9 + 1)
    ts.Fail("the header declares " + std::to_string(nnodes) + " nodes and " +
            std::to_string(ncells) +
            " cells, more than the rest of the file can hold (truncated or corrupt file?)");
  if (nnodes >= kNoIndex || ncells >= kNoIndex)
    ts.Fail("too many nodes or cells for 32-bit indices");

  NodeMap ids;
  ids.Init(nnodes);
  raw.positions.reserve(3 * nnodes);
  for (uint64_t i = 0; i < nnodes; ++i) {
    int64_t id = ts.Int("node id");
    if (id < 0) ts.Fail("node id " + std::to_string(id) + " is negative");
    if (!ids.Insert(static_cast<uint64_t>(id), static_cast<uint32_t>(i)))
      ts.Fail("node id " + std::to_string(id) + " is defined twice");
    raw.positions.push_back(ts.FiniteDouble("x coordinate"));
    raw.positions.push_back(ts.FiniteDouble("y coordinate"));
    raw.positions.push_back(ts.FiniteDouble("z coordinate"));
  }

  auto node = [&](int64_t cell_id) {
    int64_t id = ts.Int("cell node id");
    uint32_t index = id < 0 ? kNoIndex : ids.Find(static_cast<uint64_t>(id));
    if (index == kNoIndex)
      ts.Fail("cell " + std::to_string(cell_id) + " uses node id " + std::to_string(id) +
              ", which the node list does not define");
    return index;
  };
  raw.tets.reserve(4 * ncells);
  // Per cell in file order: its id and its number among the volume cells (for cell data).
  std::vector<uint64_t> cell_ids;
  std::vector<uint32_t> cell_volume;
  uint32_t volume_cells = 0;
  if (ncell_data > 0) cell_ids.reserve(ncells), cell_volume.reserve(ncells);
  for (uint64_t i = 0; i < ncells; ++i) {
    int64_t cell_id = ts.Int("cell id");
    ts.Token("material id");
    std::string_view type = ts.Token("cell type");
    const CellType* ct = nullptr;
    for (const CellType& c : kCellTypes)
      if (EqualsNoCase(type, c.name)) ct = &c;
    if (!ct)
      ts.Fail("unknown cell type '" + Printable(type) +
              "'; AVS UCD types are pt, line, tri, quad, tet, pyr, prism, hex");
    if (ncell_data > 0) {
      if (cell_id < 0) ts.Fail("cell id " + std::to_string(cell_id) + " is negative");
      cell_ids.push_back(static_cast<uint64_t>(cell_id));
      cell_volume.push_back(IsSplittable(ct->kind) ? volume_cells : kNotVolume);
    }
    if (IsSplittable(ct->kind)) {
      ++volume_cells;
      // UCD lists a pyramid's apex first; VTK's corner order has it last.
      uint32_t c[8];
      for (int k = 0; k < ct->nodes; ++k) c[k] = node(cell_id);
      if (ct->kind == CellShape::kPyramid) std::rotate(c, c + 1, c + 5);
      raw.AddCell(ct->kind, c);
      continue;
    }
    raw.CountSkipped(ct->kind);
    for (int k = 0; k < ct->nodes; ++k) node(cell_id);
  }

  // Node or cell data: "ncomp size1 size2 ...", one "label, units" line per component,
  // then per item its id and values; scalar components become fields of `out`, indexed by
  // `index_of(id)` (kNoIndex: not defined; kNotVolume: read and dropped).
  auto read_data = [&](const char* kind, uint64_t items, uint64_t nvalues, uint64_t nout,
                       auto index_of, std::vector<ScalarField>& out) {
    const std::string k(kind);
    // The data lines need at least 2 bytes per value: bound what the fields allocate.
    const uint64_t rest = text.size() - ts.pos();
    if (nvalues > rest / 2 || (items > 0 && nvalues + 1 > rest / (2 * items) + 1))
      ts.Fail("the header declares " + std::to_string(nvalues) + " data values for each of " +
              std::to_string(items) + " " + k + "s, more than the rest of the file can hold " +
              "(truncated or corrupt file?)");
    const uint64_t ncomp = ts.Unsigned(("number of " + k + " data components").c_str());
    if (ncomp > nvalues)
      ts.Fail(std::to_string(ncomp) + " " + k + " data components, but the header gives only " +
              std::to_string(nvalues) + " values per " + k);
    std::vector<uint64_t> sizes;
    uint64_t total = 0;
    for (uint64_t c = 0; c < ncomp; ++c) {
      uint64_t sz = ts.Unsigned("component size");
      if (sz == 0 || sz > nvalues)
        ts.Fail("component size " + std::to_string(sz) + " is not 1.." + std::to_string(nvalues));
      sizes.push_back(sz);
      total += sz;
    }
    if (total != nvalues)
      ts.Fail("the component sizes add up to " + std::to_string(total) + ", but the header gives " +
              std::to_string(nvalues) + " values per " + k);
    // Labels: "label, units" one per line; a scalar component becomes a field.
    std::vector<int> field_of(ncomp, -1);
    for (uint64_t c = 0; c < ncomp; ++c) {
      if (ts.AtEnd())
        ts.Fail("expected a " + k + " data label, found end of file (truncated file?)");
      std::string_view line = ts.RestOfLine();
      std::string_view label = Trim(line.substr(0, line.find(',')));
      std::string field_name =
          label.empty() ? k + "_data_" + std::to_string(c) : std::string(label);
      if (sizes[c] != 1) {
        raw.notes.push_back("skipped AVS UCD " + k + " data '" + field_name + "' with " +
                            std::to_string(sizes[c]) + " values per " + k +
                            " (only scalars are read)");
        continue;
      }
      field_of[c] = static_cast<int>(out.size());
      out.push_back({field_name, std::vector<float>(nout, 0.0f)});
    }
    for (uint64_t i = 0; i < items; ++i) {
      int64_t id = ts.Int((k + " id").c_str());
      uint32_t index = id < 0 ? kNoIndex : index_of(static_cast<uint64_t>(id));
      if (index == kNoIndex)
        ts.Fail(k + " data names " + k + " id " + std::to_string(id) + ", which the " + k +
                " list does not define");
      for (uint64_t c = 0; c < ncomp; ++c) {
        for (uint64_t j = 0; j < sizes[c]; ++j) {
          double v = ts.Double((k + " data value").c_str());
          if (field_of[c] >= 0 && index != kNotVolume)
            out[static_cast<size_t>(field_of[c])].values[index] = static_cast<float>(v);
        }
      }
    }
  };
  if (nnode_data > 0)
    read_data("node", nnodes, nnode_data, nnodes,
              [&](uint64_t id) { return ids.Find(id); }, raw.fields);
  if (ncell_data > 0) {
    // Cell ids to volume cell numbers (lower-dimensional cells' values are dropped).
    NodeMap cell_index;
    cell_index.Init(ncells);
    for (uint64_t i = 0; i < ncells; ++i)
      if (!cell_index.Insert(cell_ids[i], cell_volume[i]))
        ts.Fail("cell id " + std::to_string(cell_ids[i]) +
                " is defined twice, so the cell data cannot name it");
    read_data("cell", ncells, ncell_data, volume_cells,
              [&](uint64_t id) { return cell_index.Find(id); },
              raw.cell_fields);
  }
  return raw;
}

}  // namespace

Status CheckUcdHead(std::string_view head, const std::string& name) {
  if (head.find('\0') != std::string_view::npos)
    return Status::Error(name + ": looks binary; only the ASCII form of AVS UCD is read");
  const std::string_view first = FirstHeadToken(head, true);
  if (first.empty() || LooksNumeric(first)) return Status::Ok();
  return Status::Error(name + ": not an AVS UCD file: expected the header 'nodes cells node_data "
                              "cell_data model_data' (numbers), found '" +
                       Printable(first) + "'");
}

Result<RawMesh> ParseUcd(std::string_view bytes, const std::string& name) {
  return CatchParseErrors(name, [&]() -> Result<RawMesh> { return ReadUcd(bytes, name); });
}

}  // namespace xmpvo
