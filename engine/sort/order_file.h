// SPDX-License-Identifier: Apache-2.0
// Order files: a visibility order on disk. One cell per line, back to front, each cell
// named by its INPUT index (TetMesh::tet_input[t]: its position among the tetrahedra of
// the input file, 0-based, or among the tets its cells were split into on load, which is
// what `convert` writes), so a file stays valid whatever order the mesh was loaded in.
// Lines starting with '#' are comments; blank lines are ignored; surrounding spaces and a
// trailing '\r' are allowed. Degenerate cells (TetMesh::degenerate_cells) may be listed or
// absent: they have no tet and are dropped when read. Tets missing from a file are allowed
// (the audit reports those it meets as missing cells).
//
// The binary form is a NumPy .npy file (format version 1.0): the 6-byte magic "\x93NUMPY",
// bytes 1 and 0, a little-endian uint16 header length, an ASCII header
// "{'descr': '<u4', 'fortran_order': False, 'shape': (N,), }" padded with spaces to a
// multiple of 64 bytes and ended by '\n', then N little-endian uint32 input cell indices,
// back to front. numpy.load reads it as is; any other reader skips 10 + header-length bytes.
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

// The same as a .npy file (above), through WriteFileAtomic; the same failures.
Status WriteOrderNpy(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                     const std::string& path);
// The .npy file's bytes (what WriteOrderNpy writes), or the same failures naming `name`.
// With `fnv1a`, also Fnv1a() of those bytes (cheaper than a second pass over them).
Result<std::string> OrderNpyBytes(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                                  const std::string& name, uint64_t* fnv1a = nullptr);
// True when `path` ends in ".npy" (any case): the names `xmpvo sort --out` writes binary.
bool IsNpyPath(const std::string& path);
// WriteOrderNpy for a .npy path, else WriteOrderFile.
Status WriteOrder(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                  const std::string& path);

// Reads an order file for `mesh` (text, or .npy when it starts with the .npy magic, whatever
// its name) and returns in-memory tet indices, back to front. Errors name the file and line
// (text) or the byte offset (.npy): a line that is not a cell index, an index out of range
// (saying how many cells the mesh has), a cell listed twice (naming both lines or entries),
// a .npy header that is not a 1-D '<u4' array, data shorter or longer than the header says.
Result<std::vector<uint32_t>> ReadOrderFile(const TetMesh& mesh, const std::string& path);

// The same, from the file's contents; `name` is used in messages.
Result<std::vector<uint32_t>> ParseOrder(const TetMesh& mesh, const std::string& text,
                                         const std::string& name);
// A .npy order from its bytes; `name` is used in messages.
Result<std::vector<uint32_t>> ParseOrderNpy(const TetMesh& mesh, const std::string& bytes,
                                            const std::string& name);

}  // namespace xmpvo
