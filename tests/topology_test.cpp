// SPDX-License-Identifier: Apache-2.0
#include "engine/mesh/topology.h"

#include <gtest/gtest.h>

#include "engine/geometry/predicates.h"
#include "engine/mesh/raw_mesh.h"

namespace xmpvo {
namespace {

// An n^3 grid of unit cubes, each split into 6 Kuhn tets (conforming).
RawMesh KuhnGrid(int n, double dx = 0, double dy = 0, double dz = 0) {
  RawMesh raw;
  raw.source = "grid.test";
  auto id = [n](int i, int j, int k) { return uint32_t((k * (n + 1) + j) * (n + 1) + i); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        raw.positions.insert(raw.positions.end(), {dx + i, dy + j, dz + k});
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (const auto& p : perms) {
          int c[3] = {i, j, k};
          raw.tets.push_back(id(c[0], c[1], c[2]));
          for (int s = 0; s < 3; ++s) {
            ++c[p[s]];
            raw.tets.push_back(id(c[0], c[1], c[2]));
          }
        }
  return raw;
}

TEST(Topology, KuhnGridCountsMatchAHandCount) {
  const int n = 3;
  Result<TetMesh> mesh = FinishMesh(KuhnGrid(n));
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  Result<Topology> topo = BuildTopology(mesh.value());
  ASSERT_TRUE(topo.ok()) << topo.message();
  // 6 faces of the box, n^2 squares each, 2 triangles per square.
  EXPECT_EQ(topo->num_boundary_facets(), 6u * n * n * 2);
  EXPECT_EQ(topo->num_hull_facets, 6u * n * n * 2);  // convex: every boundary facet on the hull
  EXPECT_EQ(topo->num_components, 1u);
  // Each tet has 4 faces; interior ones are counted once.
  EXPECT_EQ(topo->interior_faces.size() * 2 + topo->num_boundary_facets(), 4u * mesh->num_tets());
  // Neighbour relation is symmetric, and the face on the other side has the same three
  // vertices, in opposite orientation.
  for (uint32_t t = 0; t < mesh->num_tets(); ++t)
    for (int k = 0; k < 4; ++k) {
      const uint32_t s = topo->neighbor(t, k);
      if (s == kNoCell) continue;
      int back = 0, j = 0;
      for (int i = 0; i < 4; ++i)
        if (topo->neighbor(s, i) == t) ++back, j = i;
      EXPECT_EQ(back, 1);
      auto f = FacetVertices(mesh.value(), 4 * t + k), g = FacetVertices(mesh.value(), 4 * s + j);
      std::array<uint32_t, 3> g_reversed = {g[0], g[2], g[1]};
      bool same_cycle = false;
      for (int r = 0; r < 3; ++r)
        same_cycle |= f[0] == g_reversed[r] && f[1] == g_reversed[(r + 1) % 3] &&
                      f[2] == g_reversed[(r + 2) % 3];
      EXPECT_TRUE(same_cycle);
    }
}

TEST(Topology, FacetsAreOrientedOutward) {
  Result<TetMesh> mesh = FinishMesh(KuhnGrid(2));
  ASSERT_TRUE(mesh.ok());
  for (uint32_t t = 0; t < mesh->num_tets(); ++t)
    for (uint32_t k = 0; k < 4; ++k) {
      const auto f = FacetVertices(mesh.value(), 4 * t + k);
      const double* opposite = mesh->position(mesh->tet(t)[k]);
      EXPECT_LT(
          Orient3d(mesh->position(f[0]), mesh->position(f[1]), mesh->position(f[2]), opposite), 0);
    }
}

TEST(Topology, CavityFacetsAreNotOnTheHull) {
  // A 3x3x3 grid without its centre cube: the 12 cavity triangles are boundary, not hull.
  RawMesh raw = KuhnGrid(3);
  RawMesh holed = raw;
  holed.tets.clear();
  const size_t centre_cube = (1 * 3 + 1) * 3 + 1;
  for (size_t t = 0; t < raw.num_tets(); ++t)
    if (t / 6 != centre_cube)
      holed.tets.insert(holed.tets.end(), &raw.tets[4 * t], &raw.tets[4 * t + 4]);
  Result<TetMesh> mesh = FinishMesh(holed);
  ASSERT_TRUE(mesh.ok());
  Result<Topology> topo = BuildTopology(mesh.value());
  ASSERT_TRUE(topo.ok());
  EXPECT_EQ(topo->num_boundary_facets(), 6u * 9 * 2 + 12);
  EXPECT_EQ(topo->num_hull_facets, 6u * 9 * 2);
  EXPECT_EQ(topo->num_components, 1u);
}

// Two unit cubes: side by side along x, the facing sides are not on the hull (20 of 24
// triangles are); offset along the diagonal, only the 3 outer sides of each are (12).
void ExpectTwoCubes(double dx, double dy, double dz, uint32_t hull_facets) {
  RawMesh a = KuhnGrid(1), b = KuhnGrid(1, dx, dy, dz);
  const uint32_t nv = uint32_t(a.num_vertices());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  for (uint32_t v : b.tets) a.tets.push_back(v + nv);
  Result<TetMesh> mesh = FinishMesh(a);
  ASSERT_TRUE(mesh.ok());
  Result<Topology> topo = BuildTopology(mesh.value());
  ASSERT_TRUE(topo.ok());
  EXPECT_EQ(topo->num_components, 2u);
  EXPECT_EQ(topo->component[0], 0u);
  EXPECT_EQ(topo->component[mesh->num_tets() - 1], 1u);
  EXPECT_EQ(topo->num_boundary_facets(), 24u);
  EXPECT_EQ(topo->num_hull_facets, hull_facets);
}

TEST(Topology, CountsDisconnectedComponents) {
  ExpectTwoCubes(5, 0, 0, 20);
  ExpectTwoCubes(5, 5, 5, 12);
}

TEST(Topology, RefusesAFaceSharedByThreeCells) {
  RawMesh raw;
  raw.source = "fan.test";
  raw.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 1, 1, 1};
  raw.tets = {0, 1, 2, 3, 0, 1, 2, 4, 0, 1, 2, 5};
  Result<TetMesh> mesh = FinishMesh(raw);
  ASSERT_TRUE(mesh.ok());
  Result<Topology> topo = BuildTopology(mesh.value());
  ASSERT_FALSE(topo.ok());
  EXPECT_NE(topo.message().find("fan.test"), std::string::npos);
  EXPECT_NE(topo.message().find("non-manifold"), std::string::npos);
  EXPECT_NE(topo.message().find("3 cells"), std::string::npos);
}

}  // namespace
}  // namespace xmpvo
