// SPDX-License-Identifier: Apache-2.0
#include "engine/mesh/structured_grid.h"

#include "engine/mesh/cell_tetrahedralizer.h"

namespace xmpvo {

uint64_t AddGridBlock(RawMesh& raw, const std::array<uint64_t, 3>& dims, uint32_t first_vertex,
                      const std::vector<uint8_t>& blanked, uint64_t first_cell,
                      const GridSplit& split) {
  const uint64_t ni = dims[0], nj = dims[1], nk = dims[2];
  if (ni < 2 || nj < 2 || nk < 2) return 0;
  auto point = [&](uint64_t i, uint64_t j, uint64_t k) { return (k * nj + j) * ni + i; };
  static constexpr int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                        {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const uint64_t hexes = (ni - 1) * (nj - 1) * (nk - 1);
  raw.tets.reserve(raw.tets.size() + 4 * split.tets_per_hex * hexes);
  raw.tet_cell.reserve(raw.tet_cell.size() + split.tets_per_hex * hexes);
  uint64_t kept = 0;
  uint32_t c[8], out[4 * kMaxTetsPerCell];
  for (uint64_t k = 0; k + 1 < nk; ++k)
    for (uint64_t j = 0; j + 1 < nj; ++j)
      for (uint64_t i = 0; i + 1 < ni; ++i) {
        bool skip = false;
        for (int v = 0; v < 8; ++v) {
          const uint64_t p = point(i + kCorner[v][0], j + kCorner[v][1], k + kCorner[v][2]);
          skip |= !blanked.empty() && blanked[p] != 0;
          c[v] = first_vertex + static_cast<uint32_t>(p);
        }
        if (skip) continue;
        const int n = SplitGridHex(c, (i + j + k) % 2 == 1, split.tets_per_hex, out);
        raw.tets.insert(raw.tets.end(), out, out + 4 * n);
        const auto cell = static_cast<uint32_t>(first_cell + (k * (nj - 1) + j) * (ni - 1) + i);
        raw.tet_cell.insert(raw.tet_cell.end(), static_cast<size_t>(n), cell);
        ++kept;
      }
  if (raw.split_cells_by_shape.empty()) raw.split_cells_by_shape.emplace_back(CellShape::kHex, 0);
  raw.split_cells_by_shape.front().second += kept;
  return kept;
}

}  // namespace xmpvo
