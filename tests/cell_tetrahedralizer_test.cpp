// SPDX-License-Identifier: Apache-2.0
#include "engine/mesh/cell_tetrahedralizer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "engine/mesh/raw_mesh.h"
#include "engine/mesh/topology.h"

namespace xmpvo {
namespace {

double TetVolume(const TetMesh& m, uint32_t t) {
  const uint32_t* c = m.tet(t);
  const double* p0 = m.position(c[0]);
  double a[3], b[3], d[3];
  for (int k = 0; k < 3; ++k) {
    a[k] = m.position(c[1])[k] - p0[k];
    b[k] = m.position(c[2])[k] - p0[k];
    d[k] = m.position(c[3])[k] - p0[k];
  }
  return (a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) +
          a[2] * (b[0] * d[1] - b[1] * d[0])) /
         6.0;
}

// A grid of (n+1)^3 points whose vertex ids are a random permutation, so that the
// smallest-index rule meets every local configuration.
struct Grid {
  int n;
  std::vector<uint32_t> id;  // grid point -> vertex id
  RawMesh raw;
  uint32_t At(int i, int j, int k) const { return id[(size_t(k) * (n + 1) + j) * (n + 1) + i]; }
  void Hex(int i, int j, int k, uint32_t c[8]) const {
    const int d[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                         {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    for (int v = 0; v < 8; ++v) c[v] = At(i + d[v][0], j + d[v][1], k + d[v][2]);
  }
};

Grid MakeGrid(int n, uint32_t seed) {
  Grid g;
  g.n = n;
  const size_t np = size_t(n + 1) * (n + 1) * (n + 1);
  g.id.resize(np);
  std::iota(g.id.begin(), g.id.end(), 0u);
  std::mt19937 rng(seed);
  std::shuffle(g.id.begin(), g.id.end(), rng);
  g.raw.source = "grid";
  g.raw.positions.resize(3 * np);
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        // Slightly sheared so that no two cells are congruent.
        const uint32_t v = g.At(i, j, k);
        g.raw.positions[3 * v] = i + 0.1 * j;
        g.raw.positions[3 * v + 1] = j + 0.05 * k;
        g.raw.positions[3 * v + 2] = k;
      }
  return g;
}

// Conformity: the volume is covered once, every interior triangle has two tets, and the
// boundary has exactly `boundary_triangles` facets (no crack where input cells meet).
void ExpectConforming(const TetMesh& mesh, double volume, uint32_t boundary_triangles) {
  double sum = 0;
  for (uint32_t t = 0; t < mesh.num_tets(); ++t) {
    const double v = TetVolume(mesh, t);
    EXPECT_GT(v, 0) << "tet " << t;
    sum += v;
  }
  EXPECT_NEAR(sum, volume, 1e-9 * volume);
  EXPECT_TRUE(mesh.degenerate_cells.empty());
  Result<Topology> topo = BuildTopology(mesh);
  ASSERT_TRUE(topo.ok()) << topo.message();
  EXPECT_EQ(topo->num_boundary_facets(), boundary_triangles);
  EXPECT_EQ(topo->num_components, 1u);
}

TEST(CellTetrahedralizer, HexGridConformsForRandomNumberings) {
  const int n = 4;
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    Grid g = MakeGrid(n, seed);
    uint32_t c[8];
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) g.Hex(i, j, k, c), g.raw.AddCell(CellShape::kHex, c);
    Result<TetMesh> mesh = FinishMesh(std::move(g.raw));
    ASSERT_TRUE(mesh.ok()) << mesh.message();
    ExpectConforming(mesh.value(), n * n * n, 12 * n * n);
    // 5 or 6 tets per hexahedron, each mapped back to its cell.
    std::vector<int> per_cell(n * n * n, 0);
    for (uint32_t t = 0; t < mesh->num_tets(); ++t) ++per_cell.at(mesh->cell_of(t));
    for (int count : per_cell) EXPECT_TRUE(count == 5 || count == 6) << count;
    ASSERT_EQ(mesh->input_cell_types.size(), 1u);
    EXPECT_EQ(mesh->input_cell_types[0].first, "hexahedron");
    EXPECT_EQ(mesh->input_cell_types[0].second, uint64_t(n * n * n));
  }
}

// Hexahedra, wedges and pyramids mixed at random: columns of wedges (each square of the
// column's base cut along a random diagonal) beside columns of hexahedra, some of those
// hexahedra replaced by six pyramids around their centre. Faces shared by different shapes
// must be cut alike too.
TEST(CellTetrahedralizer, MixedShapesConformForRandomNumberings) {
  const int n = 3;
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    Grid g = MakeGrid(n, seed);
    std::mt19937 rng(seed * 7919);
    uint32_t c[8];
    uint64_t shapes[3] = {0, 0, 0};
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int column = static_cast<int>(rng() % 3);  // 0 wedges, 1 and 2 hexahedra
        const bool other_diagonal = rng() % 2 != 0;
        for (int k = 0; k < n; ++k) {
          g.Hex(i, j, k, c);
          if (column == 0) {
            const int a = other_diagonal ? 1 : 0;  // the base is cut along corner a - a+2
            const uint32_t w0[6] = {c[a], c[a + 1], c[a + 2], c[a + 4], c[a + 5], c[a + 6]};
            const uint32_t w1[6] = {c[a],     c[a + 2], c[(a + 3) % 4],
                                    c[a + 4], c[a + 6], c[(a + 3) % 4 + 4]};
            g.raw.AddCell(CellShape::kWedge, w0);
            g.raw.AddCell(CellShape::kWedge, w1);
            shapes[1] += 2;
          } else if (rng() % 2 == 0) {
            g.raw.AddCell(CellShape::kHex, c);
            ++shapes[0];
          } else {
            const uint32_t centre = static_cast<uint32_t>(g.raw.num_vertices());
            double p[3] = {0, 0, 0};
            for (int v = 0; v < 8; ++v)
              for (int a = 0; a < 3; ++a) p[a] += g.raw.positions[3 * c[v] + a] / 8;
            g.raw.positions.insert(g.raw.positions.end(), p, p + 3);
            static constexpr int kFaces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                                 {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
            for (const auto& f : kFaces) {
              const uint32_t pyr[5] = {c[f[0]], c[f[1]], c[f[2]], c[f[3]], centre};
              g.raw.AddCell(CellShape::kPyramid, pyr);
            }
            shapes[2] += 6;
          }
        }
      }
    Result<TetMesh> mesh = FinishMesh(std::move(g.raw));
    ASSERT_TRUE(mesh.ok()) << mesh.message();
    ExpectConforming(mesh.value(), n * n * n, 12 * n * n);
    uint64_t listed = 0;
    for (const auto& [name, count] : mesh->input_cell_types) listed += count;
    EXPECT_EQ(listed, shapes[0] + shapes[1] + shapes[2]);
  }
}

// Columns of regular hexagonal (or pentagonal) prisms, stacked and side by side.
TEST(CellTetrahedralizer, PolygonalPrismsConformForRandomNumberings) {
  for (int sides : {5, 6}) {
    for (uint32_t seed = 1; seed <= 20; ++seed) {
      // Two columns sharing one side face, two layers: ring points per level and column.
      RawMesh raw;
      raw.source = "prisms";
      const double pi = std::acos(-1.0);
      std::vector<std::array<double, 2>> ring;
      for (int i = 0; i < sides; ++i)
        ring.push_back({std::cos(2 * pi * i / sides), std::sin(2 * pi * i / sides)});
      // The second column is the first mirrored across its side 0-1.
      const double mx = (ring[0][0] + ring[1][0]) / 2, my = (ring[0][1] + ring[1][1]) / 2;
      const double len = std::hypot(mx, my), ux = mx / len, uy = my / len;
      std::vector<std::array<double, 3>> pts;
      std::vector<std::vector<int>> column(2);
      for (int col = 0; col < 2; ++col)
        for (int level = 0; level < 3; ++level)
          for (int i = 0; i < sides; ++i) {
            double x = ring[i][0], y = ring[i][1];
            if (col == 1) {
              const double d = x * ux + y * uy;
              x += 2 * (len - d) * ux, y += 2 * (len - d) * uy;
            }
            int found = -1;
            for (size_t p = 0; p < pts.size(); ++p)
              if (std::abs(pts[p][0] - x) + std::abs(pts[p][1] - y) + std::abs(pts[p][2] - level) <
                  1e-9)
                found = static_cast<int>(p);
            if (found < 0) {
              found = static_cast<int>(pts.size());
              pts.push_back({x, y, double(level)});
            }
            column[col].push_back(found);
          }
      std::vector<uint32_t> id(pts.size());
      std::iota(id.begin(), id.end(), 0u);
      std::mt19937 rng(seed);
      std::shuffle(id.begin(), id.end(), rng);
      raw.positions.resize(3 * pts.size());
      for (size_t p = 0; p < pts.size(); ++p)
        for (int a = 0; a < 3; ++a) raw.positions[3 * id[p] + a] = pts[p][a];
      const CellShape shape = sides == 5 ? CellShape::kPentaPrism : CellShape::kHexaPrism;
      for (int col = 0; col < 2; ++col)
        for (int level = 0; level < 2; ++level) {
          uint32_t c[12];
          for (int i = 0; i < 2 * sides; ++i) c[i] = id[column[col][level * sides + i]];
          raw.AddCell(shape, c);
        }
      Result<TetMesh> mesh = FinishMesh(std::move(raw));
      ASSERT_TRUE(mesh.ok()) << mesh.message();
      const double area = sides * 0.5 * std::sin(2 * pi / sides);
      // Caps: 2 columns x 2 caps x (sides-2); sides: 2 columns x 2 layers x (sides-1) x 2.
      ExpectConforming(mesh.value(), 4 * area, 4 * (sides - 2) + 8 * (sides - 1));
      EXPECT_EQ(mesh->num_tets(), uint32_t(4 * (sides == 5 ? 9 : 12)));
    }
  }
}

TEST(CellTetrahedralizer, HexWithAlternatingDiagonalsMakesFive) {
  // Corners 0, 2, 5, 7 carry the smallest ids, so every face diagonal joins two of them.
  const uint32_t five[8] = {0, 4, 1, 5, 6, 2, 7, 3};
  uint32_t out[4 * kMaxTetsPerCell];
  EXPECT_EQ(SplitCell(CellShape::kHex, five, out), 5);
  const uint32_t six[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  EXPECT_EQ(SplitCell(CellShape::kHex, six, out), 6);
  const uint32_t wedge[6] = {5, 3, 1, 0, 2, 4};
  EXPECT_EQ(SplitCell(CellShape::kWedge, wedge, out), 3);
  const uint32_t pyramid[5] = {3, 1, 4, 2, 0};
  EXPECT_EQ(SplitCell(CellShape::kPyramid, pyramid, out), 2);
}

// A hexahedron collapsed to a wedge (two corners repeated, as FE codes write them) gives
// the wedge's three tets and no flat pieces.
TEST(CellTetrahedralizer, CollapsedHexDropsFlatPieces) {
  const uint32_t hex[8] = {0, 1, 2, 2, 3, 4, 5, 5};
  uint32_t out[4 * kMaxTetsPerCell];
  const int n = SplitCell(CellShape::kHex, hex, out);
  EXPECT_EQ(n, 3);
  for (int t = 0; t < n; ++t) {
    std::vector<uint32_t> v(out + 4 * t, out + 4 * t + 4);
    std::sort(v.begin(), v.end());
    EXPECT_EQ(std::adjacent_find(v.begin(), v.end()), v.end());
  }
}

TEST(CellTetrahedralizer, StructuredFiveSplitAlternatesConsistently) {
  const int n = 4;
  Grid g = MakeGrid(n, 3);
  uint32_t c[8], out[4 * kMaxTetsPerCell];
  for (int tets_per_hex : {5, 6}) {
    RawMesh raw = g.raw;
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          g.Hex(i, j, k, c);
          const int m = SplitGridHex(c, (i + j + k) % 2 == 1, tets_per_hex, out);
          // The rule's split has 6 tets, or 5 where this numbering allows it.
          EXPECT_TRUE(m == 5 || (tets_per_hex == 6 && m == 6)) << m;
          raw.tets.insert(raw.tets.end(), out, out + 4 * m);
        }
    Result<TetMesh> mesh = FinishMesh(std::move(raw));
    ASSERT_TRUE(mesh.ok()) << mesh.message();
    ExpectConforming(mesh.value(), n * n * n, 12 * n * n);
  }
}

// A hexahedron beside two tetrahedra that cut their shared quadrilateral along the other
// diagonal: refused, naming the cell and the face.
TEST(CellTetrahedralizer, RefusesQuadMeetingTetsOnTheOtherDiagonal) {
  RawMesh raw;
  raw.source = "mixed.vtk";
  // Unit cube 0..7 (VTK order) and a roof of two tets on its top face 4 5 6 7.
  const double p[10][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},     {0, 0, 1},
                           {1, 0, 1}, {1, 1, 1}, {0, 1, 1}, {0.5, 0.5, 2}, {0.5, 0.5, 2}};
  for (const auto& q : p) raw.positions.insert(raw.positions.end(), q, q + 3);
  raw.positions.resize(3 * 9);
  const uint32_t hex[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  // The rule cuts 4 5 6 7 along 4-6; these tets use 5-7.
  const uint32_t t0[4] = {4, 5, 7, 8}, t1[4] = {5, 6, 7, 8};
  raw.AddCell(CellShape::kTet, t0);
  raw.AddCell(CellShape::kTet, t1);
  raw.AddCell(CellShape::kHex, hex);
  Result<TetMesh> bad = FinishMesh(raw);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("mixed.vtk: cell 2 (hexahedron"), std::string::npos)
      << bad.message();
  EXPECT_NE(bad.message().find("other diagonal 5-7"), std::string::npos) << bad.message();

  // The same roof cut along 4-6 conforms.
  RawMesh good;
  good.source = "mixed.vtk";
  good.positions = raw.positions;
  const uint32_t g0[4] = {4, 5, 6, 8}, g1[4] = {4, 6, 7, 8};
  good.AddCell(CellShape::kTet, g0);
  good.AddCell(CellShape::kTet, g1);
  good.AddCell(CellShape::kHex, hex);
  Result<TetMesh> mesh = FinishMesh(good);
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  // Tets keep file order: the two tets first, then the cube's pieces.
  EXPECT_EQ(mesh->cell_of(0), 0u);
  EXPECT_EQ(mesh->cell_of(1), 1u);
  for (uint32_t t = 2; t < mesh->num_tets(); ++t) EXPECT_EQ(mesh->cell_of(t), 2u);
  Result<Topology> topo = BuildTopology(mesh.value());
  ASSERT_TRUE(topo.ok());
  EXPECT_EQ(topo->num_boundary_facets(), 10u + 4u);
}

TEST(CellTetrahedralizer, RefusesOutOfRangeCornerNamingTheCell) {
  RawMesh raw;
  raw.source = "x.msh";
  raw.positions.assign(3 * 8, 0.0);
  const uint32_t hex[8] = {0, 1, 2, 3, 4, 5, 6, 9};
  raw.AddCell(CellShape::kHex, hex);
  Result<TetMesh> mesh = FinishMesh(raw);
  ASSERT_FALSE(mesh.ok());
  EXPECT_NE(mesh.message().find("x.msh: cell 0 (hexahedron"), std::string::npos) << mesh.message();
}

}  // namespace
}  // namespace xmpvo
