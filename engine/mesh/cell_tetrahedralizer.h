// SPDX-License-Identifier: Apache-2.0
// Conforming tetrahedralization of hexahedra, wedges, pyramids and pentagonal/hexagonal
// prisms, without Steiner points.
//
// Every polygonal face is triangulated as a fan from its smallest global vertex index (for
// a quadrilateral: the diagonal through its smallest vertex, the rule of Dompierre, Labbé,
// Vallet and Camarero 1999). The rule depends only on the face's vertex ids, so two cells
// sharing a face cut it the same way whatever their local numbering. The cell is then
// filled by pulling: one tet from its smallest vertex v to every face triangle not
// incident to v. Each face through v is fanned from v (v is smallest there too), so no
// tet is flat for a convex cell, and no interior point is needed for any configuration:
// wedges give 3 tets, pyramids 2, hexahedra 6, pentagonal prisms 9, hexagonal prisms 12.
// A hexahedron whose six face diagonals form one inscribed tetrahedron is split into 5
// instead (that inscribed tet and the four corners around it). Non-convex or twisted
// cells can yield inverted or flat pieces; FinishMesh re-orients or reports them.
#pragma once

#include <cstdint>

#include "engine/mesh/raw_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

inline constexpr int kMaxTetsPerCell = 12;

// Splits one cell, given by CornerCount(shape) global vertex ids in VTK order, into tets
// written to `out` (4 ids each, room for kMaxTetsPerCell); returns how many. Repeated
// ids (collapsed cells) drop the faces and tets they flatten.
int SplitCell(CellShape shape, const uint32_t* corners, uint32_t* out);

// One hexahedron of a structured grid: `tets_per_hex` 5 (the inscribed tet alternates with
// the parity `odd` of i+j+k, so neighbours agree on each shared face) or 6 (SplitCell's
// rule, consistent for any numbering). Returns the number of tets written.
int SplitGridHex(const uint32_t corners[8], bool odd, int tets_per_hex, uint32_t* out);

// Replaces raw.cell_shape/cell_vertex by raw.tets and raw.tet_cell, and records the cells
// of each shape. Fails, naming the cell and its face, when a cell's vertex is out of range
// or a quadrilateral face meets tetrahedra of the file that cut it along the other
// diagonal (a non-conforming mesh).
Status TetrahedralizeCells(RawMesh& raw);

}  // namespace xmpvo
