// SPDX-License-Identifier: Apache-2.0
#include "engine/mesh/spatial_reorder.h"

#include <algorithm>
#include <array>
#include <cstdlib>

#include <gtest/gtest.h>

#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "test_paths.h"

namespace xmpvo {
namespace {

TEST(HilbertKey, NeighboursOnTheCurveAreAdjacentCells) {
  // On a 4x4x4 grid the curve visits every cell once, stepping to a face neighbour.
  std::vector<std::pair<uint64_t, std::array<int, 3>>> cells;
  const uint32_t step = 1u << 19;  // 21-bit coordinates, 4 cells per axis
  for (int x = 0; x < 4; ++x)
    for (int y = 0; y < 4; ++y)
      for (int z = 0; z < 4; ++z)
        cells.push_back({HilbertKey(x * step, y * step, z * step), {x, y, z}});
  std::sort(cells.begin(), cells.end());
  for (size_t i = 1; i < cells.size(); ++i) {
    ASSERT_NE(cells[i].first, cells[i - 1].first);
    int d = 0;
    for (int k = 0; k < 3; ++k) d += std::abs(cells[i].second[k] - cells[i - 1].second[k]);
    EXPECT_EQ(d, 1) << i;
  }
}

// The reordered mesh is the same mesh: same cells (by input index and vertex positions),
// same fields at the same points, same topology counts.
TEST(ReorderAlongHilbertCurve, PreservesTheMesh) {
  LoadOptions keep;
  keep.reorder = false;
  Result<TetMesh> a = LoadMesh(test::SharedMesh("spx.inp"), keep);
  ASSERT_TRUE(a.ok()) << a.message();
  TetMesh b = a.value();
  ReorderAlongHilbertCurve(b);
  ASSERT_EQ(a->num_tets(), b.num_tets());
  ASSERT_NE(a->tet_input, b.tet_input);  // something moved
  std::vector<uint32_t> where(a->input_cells, kNoCell);
  for (uint32_t t = 0; t < a->num_tets(); ++t) where[a->tet_input[t]] = t;
  const ScalarField& fa = a->fields.at(0);
  const ScalarField& fb = b.fields.at(0);
  for (uint32_t t = 0; t < b.num_tets(); ++t) {
    const uint32_t s = where[b.tet_input[t]];
    ASSERT_NE(s, kNoCell);
    for (int k = 0; k < 4; ++k) {
      const uint32_t vb = b.tet(t)[k], va = a->tet(s)[k];
      for (int c = 0; c < 3; ++c) ASSERT_EQ(b.position(vb)[c], a->position(va)[c]);
      ASSERT_EQ(fb.values[vb], fa.values[va]);
    }
  }
  ASSERT_EQ(b.degenerate_cells.size(), a->degenerate_cells.size());
  Result<Topology> ta = BuildTopology(a.value()), tb = BuildTopology(b);
  ASSERT_TRUE(ta.ok() && tb.ok());
  EXPECT_EQ(ta->num_boundary_facets(), tb->num_boundary_facets());
  EXPECT_EQ(ta->num_hull_facets, tb->num_hull_facets);
  EXPECT_EQ(ta->num_components, tb->num_components);
}

}  // namespace
}  // namespace xmpvo
