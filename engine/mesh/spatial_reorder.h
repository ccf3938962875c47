// SPDX-License-Identifier: Apache-2.0
// Reordering of vertices and cells along a Hilbert curve, for memory locality: topology
// building and every per-view traversal touch neighbours, which a file's arbitrary order
// scatters across memory. Cell input indices (TetMesh::tet_input) are kept, so order files
// still name cells by their position in the input file.
#pragma once

#include <cstdint>

#include "engine/mesh/tet_mesh.h"

namespace xmpvo {

// 63-bit Hilbert index of a point with integer coordinates in [0, 2^21).
uint64_t HilbertKey(uint32_t x, uint32_t y, uint32_t z);

// Renumbers vertices by the Hilbert index of their positions and tets by that of their
// centroids (ties keep the previous order, so the result is deterministic). Positions,
// fields, tets, degenerate-cell vertex indices are all remapped consistently.
void ReorderAlongHilbertCurve(TetMesh& mesh);

}  // namespace xmpvo
