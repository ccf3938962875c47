// SPDX-License-Identifier: Apache-2.0
// A mesh from VTK-style arrays in memory (what NumPy, meshio and PyVista hold): points,
// cell connectivity with offsets, VTK cell type numbers and per-point fields. Cells are
// classified as the .vtk and .vtu readers classify them (engine/io/vtk_cell_types.h):
// tetrahedra, hexahedra, voxels, wedges, pyramids and prisms (higher orders by their corners)
// are split into conforming tets as for a file (engine/mesh/cell_tetrahedralizer.h),
// lower-dimensional cells are skipped and counted, polyhedra are refused.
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
  // One value per cell given (lower-dimensional ones included, their values unused):
  // TetMesh::cell_fields, numbered as the input indices are.
  std::vector<ScalarField> cell_fields;
};

// Validates (shapes, index ranges, vertex counts per type) and builds the mesh; input
// indices are positions in `types` (for split cells: TetMesh::tet_cell, while tet_input
// numbers the tets made). Errors name the cell and its VTK type.
Result<TetMesh> BuildMesh(const CellArrays& arrays);

}  // namespace xmpvo
