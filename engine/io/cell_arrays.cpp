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
  RawMesh raw;
  raw.source = src;
  raw.positions.assign(a.points.begin(), a.points.end());
  if (num_points >= kNoCell || num_cells >= kNoCell)
    return Status::Error(src + ": more than 2^32 - 1 points or cells");
  std::vector<uint32_t> tet_cell;  // raw tet -> its position among all cells
  uint64_t quadratic = 0;
  std::string first_refused;
  for (size_t c = 0; c < num_cells; ++c) {
    const int64_t begin = a.offsets[c], end = a.offsets[c + 1];
    const std::string where =
        src + ": cell " + std::to_string(c) + " (VTK type " + std::to_string(int(a.types[c])) + ")";
    if (end < begin)
      return Status::Error(where + ": offsets decrease (" + std::to_string(begin) + " then " +
                           std::to_string(end) + ")");
    const CellShape shape = ClassifyVtkCell(a.types[c]);
    if (shape == CellShape::kUnknown)
      return Status::Error(where + ": not a VTK cell type xmpvo knows");
    if (!IsTet(shape)) {
      // Hexahedra, wedges and pyramids plug in here once the mesh splits them.
      raw.CountSkipped(shape);
      if (shape != CellShape::kLowerDim && first_refused.empty()) first_refused = where;
      continue;
    }
    const int64_t need = shape == CellShape::kTet ? 4 : 10;
    if (end - begin != need)
      return Status::Error(where + ": has " + std::to_string(end - begin) + " points, expected " +
                           std::to_string(need));
    for (int k = 0; k < 4; ++k) {
      const int64_t v = a.connectivity[size_t(begin + k)];
      if (v < 0 || uint64_t(v) >= num_points)
        return Status::Error(where + ": point index " + std::to_string(v) + " out of range (" +
                             std::to_string(num_points) + " points)");
      raw.tets.push_back(uint32_t(v));
    }
    tet_cell.push_back(uint32_t(c));
    if (shape == CellShape::kTet10) ++quadratic;
  }
  NoteQuadraticVtkTets(quadratic, raw);
  raw.fields = a.point_fields;
  Result<TetMesh> mesh = FinishMesh(std::move(raw));
  if (!mesh.ok() && !first_refused.empty())
    return Status::Error(mesh.message() +
                         " First such cell: " + first_refused.substr(src.size() + 2) + ".");
  if (!mesh.ok()) return mesh;
  for (uint32_t& i : mesh->tet_input) i = tet_cell[i];
  for (DegenerateCell& d : mesh->degenerate_cells) d.input_index = tet_cell[d.input_index];
  return mesh;
}

}  // namespace xmpvo
