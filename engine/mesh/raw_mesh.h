// RawMesh: what a reader or scene generator produces, before validation. FinishMesh turns
// it into a TetMesh: checks indices and coordinates, re-orients inverted tets, separates
// degenerate cells, and refuses non-tetrahedral volume cells.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

// How a reader classifies one input cell: tetrahedra (linear, or 10-node read as their
// corners) go to RawMesh::tets; every other known shape is only counted.
enum class CellShape : uint8_t {
  kTet,
  kTet10,
  kHex,
  kWedge,
  kPyramid,
  kOtherVolume,
  kLowerDim,
  kUnknown
};

inline bool IsTet(CellShape s) { return s == CellShape::kTet || s == CellShape::kTet10; }

struct RawMesh {
  std::string source;               // file path or scene spec, named in every message
  std::vector<double> positions;    // x,y,z per vertex
  std::vector<uint32_t> tets;       // 4 vertex indices per tet (0-based), any orientation
  std::vector<ScalarField> fields;  // per-vertex; values.size() must equal the vertex count
  // Volume cells xmpvo does not split; FinishMesh refuses a mesh that has any.
  uint64_t hexahedra = 0, wedges = 0, pyramids = 0, other_volume_cells = 0;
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
      case CellShape::kUnknown:
        break;
    }
  }

  uint64_t num_vertices() const { return positions.size() / 3; }
  uint64_t num_tets() const { return tets.size() / 4; }
};

// Validates and converts. Cell input indices are positions in `raw.tets` order, which
// readers keep equal to file order counting tetrahedra only.
Result<TetMesh> FinishMesh(RawMesh raw);

}  // namespace xmpvo
