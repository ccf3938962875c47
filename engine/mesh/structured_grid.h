// SPDX-License-Identifier: Apache-2.0
// Structured (curvilinear or rectilinear) grids as tetrahedra: the hexahedron of grid
// points (i..i+1, j..j+1, k..k+1) becomes 5 tets alternating with the parity of i+j+k, or
// 6 (SplitGridHex), so neighbouring hexahedra cut their shared faces alike.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "engine/mesh/raw_mesh.h"

namespace xmpvo {

struct GridSplit {
  int tets_per_hex = 5;
};

// Adds the cells of one block of dims[0] x dims[1] x dims[2] points whose positions are
// already in raw.positions from vertex `first_vertex` on, i fastest. `blanked` (one flag
// per point, or empty) leaves out every hexahedron with a blanked corner. Input cells are
// numbered from `first_cell`, i fastest, blanked ones included; returns the number of
// hexahedra kept. Also records them in raw.split_cells_by_shape.
uint64_t AddGridBlock(RawMesh& raw, const std::array<uint64_t, 3>& dims, uint32_t first_vertex,
                      const std::vector<uint8_t>& blanked, uint64_t first_cell,
                      const GridSplit& split);

}  // namespace xmpvo
