// SPDX-License-Identifier: Apache-2.0
// The scene keys every scene takes (degenerate, duplicate, scale, offset) and the scenes of
// the stability suite (slivers, intersecting).
#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "engine/geometry/predicates.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/raw_mesh.h"
#include "engine/mesh/topology.h"
#include "engine/scene/scene.h"

namespace xmpvo {
namespace {

RawMesh Make(const std::string& spec) {
  Result<RawMesh> r = MakeScene(spec);
  EXPECT_TRUE(r.ok()) << spec << ": " << (r.ok() ? "" : r.message());
  return r.ok() ? std::move(r.value()) : RawMesh{};
}

std::string ErrorOf(const std::string& spec) {
  Result<RawMesh> r = MakeScene(spec);
  EXPECT_FALSE(r.ok()) << spec;
  return r.ok() ? "" : r.message();
}

TEST(SceneOptionsTest, ScaleAndOffsetMapEveryCoordinate) {
  const RawMesh plain = Make("box,cells=2000");
  const RawMesh moved = Make("box,cells=2000,offset=1e6");
  const RawMesh scaled = Make("box,cells=2000,scale=1e-6");
  ASSERT_EQ(plain.positions.size(), moved.positions.size());
  ASSERT_EQ(plain.positions.size(), scaled.positions.size());
  EXPECT_EQ(plain.tets, moved.tets);
  for (size_t i = 0; i < plain.positions.size(); ++i) {
    EXPECT_EQ(moved.positions[i], plain.positions[i] + 1e6);  // exact for integers
    EXPECT_EQ(scaled.positions[i], plain.positions[i] * 1e-6);
  }
  EXPECT_EQ(plain.fields[0].values, moved.fields[0].values);
  Result<TetMesh> m = FinishMesh(Make("rings,cells=3000,offset=1e6,scale=2"));
  ASSERT_TRUE(m.ok()) << m.message();
  EXPECT_EQ(m->reoriented_cells, 0u);
  EXPECT_TRUE(m->degenerate_cells.empty());
}

TEST(SceneOptionsTest, DegenerateCellsAreLeftOutByTheReader) {
  const RawMesh plain = Make("cheese,cells=8000");
  const RawMesh raw = Make("cheese,cells=8000,degenerate=10");
  ASSERT_EQ(raw.num_tets(), plain.num_tets() + 10);
  Result<TetMesh> m = FinishMesh(raw);
  ASSERT_TRUE(m.ok()) << m.message();
  EXPECT_EQ(m->num_tets(), plain.num_tets());
  ASSERT_EQ(m->degenerate_cells.size(), 10u);
  int repeated = 0;
  for (const DegenerateCell& d : m->degenerate_cells) {
    EXPECT_GE(d.input_index, plain.num_tets());
    repeated += d.repeated_vertex ? 1 : 0;
  }
  EXPECT_EQ(repeated, 5);  // the others are four distinct coplanar vertices
}

TEST(SceneOptionsTest, DuplicateUnusedKeepsTheTopology) {
  Result<TetMesh> plain = LoadMesh("builtin:box,cells=2000");
  Result<TetMesh> dup = LoadMesh("builtin:box,cells=2000,duplicate=unused");
  ASSERT_TRUE(plain.ok() && dup.ok());
  EXPECT_EQ(dup->num_vertices(), 2 * plain->num_vertices());
  EXPECT_EQ(dup->tet_vertex, plain->tet_vertex);
  Result<Topology> t = BuildTopology(dup.value());
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->num_components, 1u);
}

TEST(SceneOptionsTest, DuplicateCrackSplitsTheMeshAlongCoincidentFacets) {
  Result<TetMesh> plain = LoadMesh("builtin:box,cells=2000");
  Result<TetMesh> crack = LoadMesh("builtin:box,cells=2000,duplicate=crack");
  ASSERT_TRUE(plain.ok() && crack.ok());
  Result<Topology> tp = BuildTopology(plain.value());
  Result<Topology> tc = BuildTopology(crack.value());
  ASSERT_TRUE(tp.ok() && tc.ok());
  EXPECT_EQ(tc->num_components, 2u);
  EXPECT_GT(tc->num_boundary_facets(), tp->num_boundary_facets());
  // The new boundary facets are not on the hull: they lie inside the box, in pairs.
  const uint32_t new_facets = tc->num_boundary_facets() - tp->num_boundary_facets();
  EXPECT_EQ(new_facets % 2, 0u);
  EXPECT_EQ(tc->num_boundary_facets() - tc->num_hull_facets, new_facets);
}

TEST(SceneOptionsTest, SliversAreValidIllShapedAndDisjoint) {
  Result<TetMesh> m = LoadMesh("builtin:slivers,cells=1500,flat=1e-4");
  ASSERT_TRUE(m.ok()) << m.message();
  EXPECT_EQ(m->reoriented_cells, 0u);
  EXPECT_TRUE(m->degenerate_cells.empty());
  EXPECT_NEAR(double(m->num_tets()), 1500, 100);
  Result<Topology> t = BuildTopology(m.value());
  ASSERT_TRUE(t.ok()) << t.message();
  // Every free cell is its own component; the slab and the bundle are one each.
  const uint32_t free_cells = m->num_tets() - 384 - 288;
  EXPECT_EQ(t->num_components, free_cells + 2);
  // Volume over the cube of the longest edge: tiny for every cell.
  double worst = 0;
  for (uint32_t c = 0; c < m->num_tets(); ++c) {
    const uint32_t* q = m->tet(c);
    double longest = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        const double* a = m->position(q[i]);
        const double* b = m->position(q[j]);
        longest = std::max(longest, std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]));
      }
    const double* p0 = m->position(q[0]);
    double u[3][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) u[i][k] = m->position(q[i + 1])[k] - p0[k];
    const double det = u[0][0] * (u[1][1] * u[2][2] - u[1][2] * u[2][1]) -
                       u[0][1] * (u[1][0] * u[2][2] - u[1][2] * u[2][0]) +
                       u[0][2] * (u[1][0] * u[2][1] - u[1][1] * u[2][0]);
    EXPECT_GT(det, 0) << "tet " << c;
    worst = std::max(worst, det / 6 / (longest * longest * longest));
  }
  EXPECT_LT(worst, 1e-3);
}

TEST(SceneOptionsTest, IntersectingCellsShareTheOrigin) {
  Result<TetMesh> m = LoadMesh("builtin:intersecting");
  ASSERT_TRUE(m.ok()) << m.message();
  ASSERT_EQ(m->num_tets(), 2u);
  const double origin[3] = {0, 0, 0};
  for (uint32_t t = 0; t < 2; ++t)
    for (int k = 0; k < 4; ++k) {
      const auto f = FacetVertices(m.value(), 4 * t + k);
      EXPECT_LT(Orient3d(m->position(f[0]), m->position(f[1]), m->position(f[2]), origin), 0)
          << "tet " << t << " face " << k << ": the origin must be strictly inside";
    }
  Result<TetMesh> many = LoadMesh("builtin:intersecting,cells=20");
  ASSERT_TRUE(many.ok());
  EXPECT_EQ(many->num_tets(), 20u);
}

TEST(SceneOptionsTest, BadValuesAreErrors) {
  EXPECT_NE(ErrorOf("box,duplicate=yes")
                .find("bad value 'yes' for duplicate (expected unused or "
                      "crack)"),
            std::string::npos);
  EXPECT_NE(ErrorOf("box,scale=0").find("bad value '0' for scale"), std::string::npos);
  EXPECT_NE(ErrorOf("box,offset=abc").find("bad value 'abc' for offset"), std::string::npos);
  EXPECT_NE(ErrorOf("box,degenerate=-1").find("bad value '-1' for degenerate"), std::string::npos);
  EXPECT_NE(ErrorOf("box,scale=2,scale=3").find("given twice"), std::string::npos);
  EXPECT_NE(ErrorOf("slivers,flat=0").find("bad value '0' for flat"), std::string::npos);
  EXPECT_NE(ErrorOf("intersecting,cells=1").find("out of range"), std::string::npos);
}

}  // namespace
}  // namespace xmpvo
