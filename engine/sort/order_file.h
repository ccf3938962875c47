// Order files: a visibility order on disk. One cell per line, back to front, each cell
// named by its INPUT index (TetMesh::tet_input[t]: its position among the tetrahedra of
// the input file, 0-based, or among the tets its cells were split into on load, which is
// what `convert` writes), so a file stays valid whatever order the mesh was loaded in.
// Lines starting with '#' are comments; blank lines are ignored; surrounding spaces and a
// trailing '\r' are allowed. Degenerate cells (TetMesh::degenerate_cells) may be listed or
// absent: they have no tet and are dropped when read. Tets missing from a file are allowed
// (the audit reports those it meets as missing cells).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

// Writes `order_tets` (in-memory tet indices, back to front) as input indices, one per
// line after a short '#' header, through WriteFileAtomic. Fails on a tet index out of
// range or listed twice, or when the file cannot be written.
Status WriteOrderFile(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                      const std::string& path);

// The opt-in sidecar of an order file (`sort --cells-out`): after a '#' header, line i
// names the input volume cell (0-based, file order) that the tet on line i of the order
// file was cut from. For a mesh of tetrahedra it repeats the order file; for hexahedra,
// prisms, ... the same cell appears once per tet it was split into.
Status WriteOrderCellsFile(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                           const std::string& path);

// Reads an order file for `mesh` and returns in-memory tet indices, back to front.
// Errors name the file and line: a line that is not a cell index, an index out of range
// (saying how many cells the mesh has), a cell listed twice (naming both lines).
Result<std::vector<uint32_t>> ReadOrderFile(const TetMesh& mesh, const std::string& path);

// The same, from the file's contents; `name` is used in messages.
Result<std::vector<uint32_t>> ParseOrder(const TetMesh& mesh, const std::string& text,
                                         const std::string& name);

}  // namespace xmpvo
