// SPDX-License-Identifier: Apache-2.0
#include "engine/mesh/raw_mesh.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "engine/geometry/predicates.h"
#include "engine/mesh/cell_tetrahedralizer.h"
#include "engine/util/parallel.h"

namespace xmpvo {

namespace {

std::string VolumeCellRefusal(const RawMesh& raw) {
  std::string kinds;
  auto add = [&](uint64_t n, const char* what) {
    if (n == 0) return;
    if (!kinds.empty()) kinds += ", ";
    kinds += std::to_string(n) + " " + what;
  };
  add(raw.hexahedra, "hexahedra");
  add(raw.wedges, "wedges");
  add(raw.pyramids, "pyramids");
  add(raw.polyhedra, "polyhedra");
  add(raw.other_volume_cells - raw.polyhedra, "other volume cells");
  return raw.source + ": contains " + kinds +
         "; xmpvo splits tetrahedra, hexahedra, voxels, wedges, pyramids and pentagonal or "
         "hexagonal prisms (and their higher-order variants, by their corners), not these. "
         "Split them into tetrahedra first (ParaView: Filters > Tetrahedralize; VTK: "
         "vtkDataSetTriangleFilter) and load the result.";
}

}  // namespace

const char* CellShapeName(CellShape s) {
  switch (s) {
    case CellShape::kTet:
    case CellShape::kTet10:
      return "tetrahedron";
    case CellShape::kHex:
      return "hexahedron";
    case CellShape::kWedge:
      return "wedge";
    case CellShape::kPyramid:
      return "pyramid";
    case CellShape::kPentaPrism:
      return "pentagonal prism";
    case CellShape::kHexaPrism:
      return "hexagonal prism";
    case CellShape::kOtherVolume:
      return "other volume cell";
    case CellShape::kLowerDim:
      return "lower-dimensional element";
    case CellShape::kUnknown:
      break;
  }
  return "unknown cell";
}

Result<TetMesh> FinishMesh(RawMesh raw) {
  if (raw.hexahedra + raw.wedges + raw.pyramids + raw.other_volume_cells > 0)
    return Status::Error(VolumeCellRefusal(raw));
  // The input volume cells a cell field must cover: exactly the cells listed (split here),
  // or one per tet; readers that split cells themselves (structured grids) number theirs.
  const bool reader_split = raw.cell_shape.empty() && !raw.tet_cell.empty();
  const uint64_t listed_cells = raw.cell_shape.empty() ? raw.num_tets() : raw.cell_shape.size();
  if (!raw.cell_shape.empty()) {
    if (Status s = TetrahedralizeCells(raw); !s.ok()) return s;
  }
  if (!raw.tet_cell.empty() && raw.tet_cell.size() != raw.tets.size() / 4)
    return Status::Error(raw.source + ": internal reader error: tet_cell does not match tets");
  if (raw.positions.size() % 3 != 0 || raw.tets.size() % 4 != 0)
    return Status::Error(raw.source + ": internal reader error: ragged position or cell arrays");
  const uint64_t nv = raw.num_vertices(), nt = raw.num_tets();
  if (nv >= kNoCell || nt >= kNoCell)
    return Status::Error(raw.source + ": " + std::to_string(nv) + " vertices and " +
                         std::to_string(nt) +
                         " cells: xmpvo's 32-bit indices hold fewer than 2^32-1 of each");
  if (nt == 0)
    return Status::Error(raw.source + ": no tetrahedra found (" +
                         std::to_string(raw.ignored_elements) +
                         " lower-dimensional elements were skipped); xmpvo renders volume meshes");
  for (uint64_t v = 0; v < nv; ++v)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(raw.positions[3 * v + k]))
        return Status::Error(raw.source + ": vertex " + std::to_string(v) +
                             " has a non-finite coordinate (NaN or infinity); fix or remove it");
  // Outside this range the exact predicates could overflow or underflow (predicates.h).
  for (uint64_t v = 0; v < nv; ++v)
    for (int k = 0; k < 3; ++k)
      if (const double x = raw.positions[3 * v + k]; !InExactRange(x))
        return Status::Error(raw.source + ": vertex " + std::to_string(v) + " (0-based): " +
                             "xyz"[k] + " = " + FormatCoordinate(x) + " " + ExactRangeProblem(x));
  for (const ScalarField& f : raw.fields)
    if (f.values.size() != nv)
      return Status::Error(raw.source + ": field '" + f.name + "' has " +
                           std::to_string(f.values.size()) + " values for " + std::to_string(nv) +
                           " vertices");
  if (!raw.cell_fields.empty()) {
    uint64_t cells = listed_cells;
    if (reader_split) {
      cells = 0;  // at least one past the largest cell number (blanked cells have values too)
      for (uint32_t c : raw.tet_cell) cells = std::max<uint64_t>(cells, uint64_t(c) + 1);
    }
    for (const ScalarField& f : raw.cell_fields)
      if (reader_split ? f.values.size() < cells : f.values.size() != cells)
        return Status::Error(raw.source + ": cell field '" + f.name + "' has " +
                             std::to_string(f.values.size()) + " values for " +
                             std::to_string(cells) + " volume cells");
  }
  for (uint64_t t = 0; t < nt; ++t)
    for (int k = 0; k < 4; ++k)
      if (raw.tets[4 * t + k] >= nv)
        return Status::Error(raw.source + ": cell " + std::to_string(t) +
                             " (0-based, tetrahedra in file order) " + "refers to vertex " +
                             std::to_string(raw.tets[4 * t + k]) + " but there are only " +
                             std::to_string(nv) + " vertices");

  // Orientation and degeneracy, decided by the exact predicate: 0 = degenerate,
  // -1 = inverted (flip), +1 = as is.
  std::vector<int8_t> sign(nt);
  const double* p = raw.positions.data();
  ParallelFor<uint64_t>(0, nt, 4096, [&](uint64_t t) {
    const uint32_t* c = &raw.tets[4 * t];
    if (c[0] == c[1] || c[0] == c[2] || c[0] == c[3] || c[1] == c[2] || c[1] == c[3] ||
        c[2] == c[3]) {
      sign[t] = 0;
      return;
    }
    sign[t] = static_cast<int8_t>(Orient3d(p + 3 * c[0], p + 3 * c[1], p + 3 * c[2], p + 3 * c[3]));
  });

  TetMesh mesh;
  mesh.source = std::move(raw.source);
  mesh.input_cells = static_cast<uint32_t>(nt);
  mesh.ignored_elements = raw.ignored_elements;
  mesh.notes = std::move(raw.notes);
  mesh.tet_vertex.reserve(raw.tets.size());
  mesh.tet_input.reserve(nt);
  if (!raw.tet_cell.empty()) mesh.tet_cell.reserve(nt);
  if (raw.split_cells_by_shape.empty()) {
    mesh.input_cell_types.emplace_back(CellShapeName(CellShape::kTet), nt);
  } else {
    for (const auto& [shape, count] : raw.split_cells_by_shape)
      mesh.input_cell_types.emplace_back(CellShapeName(shape), count);
  }
  for (uint64_t t = 0; t < nt; ++t) {
    const uint32_t* c = &raw.tets[4 * t];
    if (sign[t] == 0) {
      DegenerateCell d;
      d.input_index = static_cast<uint32_t>(t);
      d.cell = raw.tet_cell.empty() ? d.input_index : raw.tet_cell[t];
      d.vertex = {c[0], c[1], c[2], c[3]};
      d.repeated_vertex = c[0] == c[1] || c[0] == c[2] || c[0] == c[3] || c[1] == c[2] ||
                          c[1] == c[3] || c[2] == c[3];
      mesh.degenerate_cells.push_back(d);
      continue;
    }
    if (sign[t] < 0) {
      mesh.tet_vertex.insert(mesh.tet_vertex.end(), {c[0], c[1], c[3], c[2]});
      ++mesh.reoriented_cells;
    } else {
      mesh.tet_vertex.insert(mesh.tet_vertex.end(), {c[0], c[1], c[2], c[3]});
    }
    mesh.tet_input.push_back(static_cast<uint32_t>(t));
    if (!raw.tet_cell.empty()) mesh.tet_cell.push_back(raw.tet_cell[t]);
  }
  if (mesh.tet_vertex.empty())
    return Status::Error(mesh.source + ": all " + std::to_string(nt) +
                         " tetrahedra are degenerate (zero volume or a repeated vertex)");
  mesh.positions = std::move(raw.positions);
  mesh.fields = std::move(raw.fields);
  mesh.cell_fields = std::move(raw.cell_fields);
  return mesh;
}

}  // namespace xmpvo
