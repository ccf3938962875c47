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

struct RawMesh {
  std::string source;               // file path or scene spec, named in every message
  std::vector<double> positions;    // x,y,z per vertex
  std::vector<uint32_t> tets;       // 4 vertex indices per tet (0-based), any orientation
  std::vector<ScalarField> fields;  // per-vertex; values.size() must equal the vertex count
  // Volume cells xmpvo does not split; FinishMesh refuses a mesh that has any.
  uint64_t hexahedra = 0, wedges = 0, pyramids = 0, other_volume_cells = 0;
  uint64_t ignored_elements = 0;   // lower-dimensional elements, skipped and counted
  std::vector<std::string> notes;  // e.g. "read 10-node tetrahedra as their 4 corners"

  uint64_t num_vertices() const { return positions.size() / 3; }
  uint64_t num_tets() const { return tets.size() / 4; }
};

// Validates and converts. Cell input indices are positions in `raw.tets` order, which
// readers keep equal to file order counting tetrahedra only.
Result<TetMesh> FinishMesh(RawMesh raw);

}  // namespace xmpvo
