// SPDX-License-Identifier: Apache-2.0
#include "engine/io/cell_arrays.h"

#include "engine/io/vtk_cell_types.h"
#include "engine/mesh/raw_mesh.h"

namespace xmpvo {

Result<TetMesh> BuildMesh(const CellArrays& a) {
  const std::string& src = a.source;
  if (a.points.size() % 3 != 0)
    return Status::Error(src + ": points must hold x,y,z per point (" +
                         std::to_string(a.points.size()) + " numbers is not a multiple of 3)");
  const uint64_t num_points = a.points.size() / 3;
  const size_t num_cells = a.types.size();
  if (a.offsets.size() != num_cells + 1)
    return Status::Error(src + ": offsets must have one entry per cell plus one (" +
                         std::to_string(num_cells) + " cell types, " +
                         std::to_string(a.offsets.size()) + " offsets)");
  if (a.offsets[0] != 0 || uint64_t(a.offsets[num_cells]) != a.connectivity.size())
    return Status::Error(src + ": offsets must start at 0 and end at the connectivity's length (" +
                         std::to_string(a.connectivity.size()) + ")");
  for (const ScalarField& f : a.cell_fields)
    if (f.values.size() != num_cells)
      return Status::Error(src + ": cell field '" + f.name + "' has " +
                           std::to_string(f.values.size()) + " values for " +
                           std::to_string(num_cells) + " cells (one per cell given)");
  RawMesh raw;
  raw.source = src;
  raw.positions.assign(a.points.begin(), a.points.end());
  if (num_points >= kNoCell || num_cells >= kNoCell)
    return Status::Error(src + ": more than 2^32 - 1 points or cells");
  // Position among all cells given of each volume cell added, in AddCell order.
  std::vector<uint32_t> given;
  uint64_t quadratic = 0, higher_order = 0;
  for (size_t c = 0; c < num_cells; ++c) {
    const int64_t begin = a.offsets[c], end = a.offsets[c + 1];
    const int64_t type = a.types[c];
    const std::string where =
        src + ": cell " + std::to_string(c) + " (VTK type " + std::to_string(type) + ")";
    if (end < begin)
      return Status::Error(where + ": offsets decrease (" + std::to_string(begin) + " then " +
                           std::to_string(end) + ")");
    const VtkCellType ct = ClassifyVtkCell(type);
    if (ct.shape == CellShape::kUnknown)
      return Status::Error(where + ": not a VTK cell type xmpvo knows");
    if (!IsSplittable(ct.shape)) {
      CountSkippedVtkCell(type, ct.shape, raw);  // lower-dimensional: skipped; polyhedra: refused
      continue;
    }
    if (std::string e = VtkCellSizeError(ct, type, end - begin); !e.empty())
      return Status::Error(where + ": " + e);
    const int corners = CornerCount(ct.shape);
    quadratic += ct.shape == CellShape::kTet10;
    higher_order += ct.shape != CellShape::kTet10 && end - begin != corners;
    uint32_t v[12];
    for (int k = 0; k < corners; ++k) {
      const int64_t p = a.connectivity[size_t(begin + VtkCornerPoint(ct, k))];
      if (p < 0 || uint64_t(p) >= num_points)
        return Status::Error(where + ": point index " + std::to_string(p) + " out of range (" +
                             std::to_string(num_points) + " points)");
      v[k] = uint32_t(p);
    }
    raw.AddCell(ct.shape, v);
    given.push_back(uint32_t(c));
  }
  NoteQuadraticVtkTets(quadratic, raw);
  NoteHigherOrderVtkCells(higher_order, raw);
  raw.fields = a.point_fields;
  Result<TetMesh> mesh = FinishMesh(std::move(raw));
  if (!mesh.ok()) return mesh;
  // Input indices become positions among the cells given (lower-dimensional ones included).
  // Tets only: each tet is a cell. Split cells: tet_input stays the tet's position among
  // the tets made (what orders list), tet_cell names the cell given it was cut from.
  if (mesh->tet_cell.empty()) {
    for (uint32_t& i : mesh->tet_input) i = given[i];
    for (DegenerateCell& d : mesh->degenerate_cells) d.input_index = given[d.input_index];
  } else {
    for (uint32_t& i : mesh->tet_cell) i = given[i];
  }
  mesh->cell_fields = a.cell_fields;
  return mesh;
}

}  // namespace xmpvo
