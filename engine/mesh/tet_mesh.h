// SPDX-License-Identifier: Apache-2.0
// TetMesh: the one in-memory model of a tetrahedral mesh that everything downstream uses.
// Struct-of-arrays with 32-bit indices (Geogram style): tet t has vertices
// tet_vertex[4*t+k], k = 0..3, stored with positive orientation, i.e.
// det[p1-p0, p2-p0, p3-p0] > 0. Degenerate input cells (zero volume or a repeated vertex)
// are not stored as tets: they are listed in `degenerate_cells` and kept out of sorting.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace xmpvo {

inline constexpr uint32_t kNoCell = 0xFFFFFFFFu;

// A named scalar: one value per vertex (TetMesh::fields) or per input cell (cell_fields).
struct ScalarField {
  std::string name;
  std::vector<float> values;
};

// A degenerate input cell: its index in the input file and its vertex indices.
struct DegenerateCell {
  uint32_t input_index = 0;  // among the tets read or made
  uint32_t cell = 0;         // the input volume cell it came from
  std::array<uint32_t, 4> vertex{};
  bool repeated_vertex = false;  // else: four distinct but coplanar vertices
};

struct TetMesh {
  std::string source;                // file path or builtin: spec, for messages
  std::vector<double> positions;     // x,y,z per vertex
  std::vector<uint32_t> tet_vertex;  // 4 per tet, positive orientation
  std::vector<uint32_t> tet_input;   // per tet: its index among the tets read (or made on load)
  // Per tet: the input volume cell (file order, 0-based) it was cut from, for meshes with
  // cells other than tets; empty when every tet is an input cell (then cell = tet_input).
  std::vector<uint32_t> tet_cell;
  std::vector<ScalarField> fields;  // per-vertex scalars
  // Cell-centred scalars (VTK CellData, ...): one value per input volume cell, so tet t
  // carries values[cell_of(t)]; every tet cut from a cell shares its value.
  std::vector<ScalarField> cell_fields;
  std::vector<DegenerateCell> degenerate_cells;
  uint32_t input_cells = 0;  // tetrahedra read or made, degenerate ones included
  // Input volume cells by shape name ("hexahedron": 37479, ...), in first-seen order.
  std::vector<std::pair<std::string, uint64_t>> input_cell_types;
  uint32_t reoriented_cells = 0;   // input tets with negative orientation, flipped
  uint64_t ignored_elements = 0;   // non-volume elements (points, lines, triangles, quads)
  std::vector<std::string> notes;  // what a reader skipped or interpreted, for `info`

  uint32_t num_vertices() const { return static_cast<uint32_t>(positions.size() / 3); }
  uint32_t num_tets() const { return static_cast<uint32_t>(tet_vertex.size() / 4); }
  // The input volume cell of tet t.
  uint32_t cell_of(uint32_t t) const { return tet_cell.empty() ? tet_input[t] : tet_cell[t]; }
  const double* position(uint32_t v) const { return &positions[3 * static_cast<size_t>(v)]; }
  const uint32_t* tet(uint32_t t) const { return &tet_vertex[4 * static_cast<size_t>(t)]; }
  const ScalarField* field(const std::string& name) const {
    for (const ScalarField& f : fields)
      if (f.name == name) return &f;
    return nullptr;
  }
  const ScalarField* cell_field(const std::string& name) const {
    for (const ScalarField& f : cell_fields)
      if (f.name == name) return &f;
    return nullptr;
  }
};

// The axis-aligned box of all vertices (lo = hi = 0 for a mesh without vertices).
struct BoundingBox {
  std::array<double, 3> lo{0, 0, 0}, hi{0, 0, 0};
};
inline BoundingBox VertexBounds(const TetMesh& mesh) {
  BoundingBox b;
  for (uint32_t v = 0; v < mesh.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k) {
      const double x = mesh.position(v)[k];
      if (v == 0 || x < b.lo[k]) b.lo[k] = x;
      if (v == 0 || x > b.hi[k]) b.hi[k] = x;
    }
  return b;
}

}  // namespace xmpvo
