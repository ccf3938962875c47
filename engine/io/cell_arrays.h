// SPDX-License-Identifier: Apache-2.0
// A mesh from VTK-style arrays in memory (what NumPy, meshio and PyVista hold): points,
// cell connectivity with offsets, VTK cell type numbers and per-point fields. Cells are
// classified as the .vtk and .vtu readers classify them (engine/io/vtk_cell_types.h):
// tetrahedra (type 10, or 24 read as its 4 corners) become tets, lower-dimensional cells
// are skipped and counted, other volume cells are refused by FinishMesh as for a file.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

struct CellArrays {
  std::string source = "arrays";   // named in every message
  std::span<const double> points;  // x,y,z per point
  std::span<const int64_t> connectivity;
  std::span<const int64_t> offsets;  // cells + 1 entries: cell c is [offsets[c], offsets[c+1])
  std::span<const uint8_t> types;    // VTK type per cell
  std::vector<ScalarField> point_fields;
};

// Validates (shapes, index ranges, vertex counts per type) and builds the mesh; cell input
// indices are positions in `types`. Errors name the cell and its VTK type.
Result<TetMesh> BuildMesh(const CellArrays& arrays);

}  // namespace xmpvo
