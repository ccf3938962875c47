// SPDX-License-Identifier: Apache-2.0
// RawMesh: what a reader or scene generator produces, before validation. FinishMesh turns
// it into a TetMesh: splits hexahedra, wedges, pyramids and prisms into tetrahedra
// (cell_tetrahedralizer.h), checks indices and coordinates, re-orients inverted tets,
// separates degenerate cells, and refuses volume cells it cannot split (polyhedra, ...).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

// How a reader classifies one input cell. Tetrahedra (linear, or 10-node read as their
// corners), hexahedra, wedges, pyramids and pentagonal/hexagonal prisms are read by their
// corners (RawMesh::AddCell); other volume cells and lower-dimensional ones are counted.
// Corner order is VTK's: hexahedron 0-3 one face and 4-7 the opposite one (i joined to
// i+4); wedge triangles 0-2 and 3-5; pyramid base 0-3, apex 4; an n-gonal prism's caps
// 0..n-1 and n..2n-1.
enum class CellShape : uint8_t {
  kTet,
  kTet10,
  kHex,
  kWedge,
  kPyramid,
  kPentaPrism,
  kHexaPrism,
  kOtherVolume,
  kLowerDim,
  kUnknown
};

inline bool IsTet(CellShape s) { return s == CellShape::kTet || s == CellShape::kTet10; }

// Corners of a shape read by its corners, 0 for the others.
inline int CornerCount(CellShape s) {
  switch (s) {
    case CellShape::kTet:
    case CellShape::kTet10:
      return 4;
    case CellShape::kHex:
      return 8;
    case CellShape::kWedge:
      return 6;
    case CellShape::kPyramid:
      return 5;
    case CellShape::kPentaPrism:
      return 10;
    case CellShape::kHexaPrism:
      return 12;
    default:
      return 0;
  }
}
inline bool IsSplittable(CellShape s) { return CornerCount(s) > 0; }

// "tetrahedron", "hexahedron", ... (the names `info` lists input cells by).
const char* CellShapeName(CellShape s);

struct RawMesh {
  std::string source;               // file path or scene spec, named in every message
  std::vector<double> positions;    // x,y,z per vertex
  std::vector<uint32_t> tets;       // 4 vertex indices per tet (0-based), any orientation
  std::vector<ScalarField> fields;  // per-vertex; values.size() must equal the vertex count
  // Per input volume cell, numbered as TetMesh::cell_of numbers them (file order, lower-
  // dimensional elements not counted; structured grids i fastest, blanked cells included).
  std::vector<ScalarField> cell_fields;
  // Volume cells of every shape in file order, tetrahedra included, once a reader has met a
  // cell that is not one (AddCell moves `tets` here then): shape per cell, corners in
  // cell_vertex (CornerCount(shape) each). FinishMesh splits them into `tets`.
  std::vector<CellShape> cell_shape;
  std::vector<uint32_t> cell_vertex;
  // Readers that split cells themselves (structured grids) fill `tets` and give the input
  // cell of each tet here, with the number of input cells of each shape in
  // split_cells_by_shape; empty when every tet is its own input cell.
  std::vector<uint32_t> tet_cell;
  std::vector<std::pair<CellShape, uint64_t>> split_cells_by_shape;
  // Volume cells xmpvo does not split; FinishMesh refuses a mesh that has any. (hexahedra,
  // wedges and pyramids are counted by readers that do not read them, e.g. tests.)
  uint64_t hexahedra = 0, wedges = 0, pyramids = 0, other_volume_cells = 0;
  uint64_t polyhedra = 0;          // of other_volume_cells: VTK 42 / Gmsh polyhedra
  uint64_t ignored_elements = 0;   // lower-dimensional elements, skipped and counted
  std::vector<std::string> notes;  // e.g. "read 10-node tetrahedra as their 4 corners"

  // Counts a cell that is not read: a volume cell FinishMesh will refuse, or a
  // lower-dimensional element it skips. Tetrahedra and unknown shapes (an error in every
  // reader) are not counted here.
  void CountSkipped(CellShape s) {
    switch (s) {
      case CellShape::kHex:
        ++hexahedra;
        break;
      case CellShape::kWedge:
        ++wedges;
        break;
      case CellShape::kPyramid:
        ++pyramids;
        break;
      case CellShape::kOtherVolume:
        ++other_volume_cells;
        break;
      case CellShape::kLowerDim:
        ++ignored_elements;
        break;
      case CellShape::kTet:
      case CellShape::kTet10:
      case CellShape::kPentaPrism:
      case CellShape::kHexaPrism:
      case CellShape::kUnknown:
        break;
    }
  }

  // Adds a volume cell by its corners (CornerCount(s) of them, VTK order).
  void AddCell(CellShape s, const uint32_t* corners) {
    if (s == CellShape::kTet10) s = CellShape::kTet;
    if (s == CellShape::kTet && cell_shape.empty()) {
      tets.insert(tets.end(), corners, corners + 4);
      return;
    }
    if (cell_shape.empty() && !tets.empty()) {
      cell_shape.assign(tets.size() / 4, CellShape::kTet);
      cell_vertex = std::move(tets);
      tets.clear();
    }
    cell_shape.push_back(s);
    cell_vertex.insert(cell_vertex.end(), corners, corners + CornerCount(s));
  }

  uint64_t num_vertices() const { return positions.size() / 3; }
  uint64_t num_tets() const { return tets.size() / 4; }
};

// Validates and converts. Tet input indices (TetMesh::tet_input) are positions in
// `raw.tets` after the split, which for a file of tetrahedra is file order counting
// tetrahedra only; TetMesh::tet_cell names the input volume cell of each.
Result<TetMesh> FinishMesh(RawMesh raw);

}  // namespace xmpvo
