// SPDX-License-Identifier: Apache-2.0
#include "engine/geometry/convex_hull.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "engine/geometry/predicates.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "tests/test_paths.h"

namespace xmpvo {
namespace {

using Cell = std::array<int, 3>;

struct Surface {
  std::vector<double> pos;
  std::vector<uint32_t> tri;
  size_t NumTriangles() const { return tri.size() / 3; }
};

// The boundary of a union of unit voxels: every face between a solid and an empty cell,
// split into two triangles whose normals point out of the solid.
Surface VoxelSurface(const std::set<Cell>& cells) {
  Surface s;
  std::map<Cell, uint32_t> index;
  auto vertex = [&](const Cell& p) {
    auto [it, inserted] = index.emplace(p, uint32_t(index.size()));
    if (inserted) s.pos.insert(s.pos.end(), {double(p[0]), double(p[1]), double(p[2])});
    return it->second;
  };
  for (const Cell& c : cells) {
    for (int d = 0; d < 3; ++d) {
      for (int side : {-1, 1}) {
        Cell nb = c;
        nb[d] += side;
        if (cells.count(nb)) continue;
        const int d1 = (d + 1) % 3, d2 = (d + 2) % 3;  // e1 x e2 = +axis d
        Cell base = c;
        if (side > 0) base[d] += 1;
        Cell q[4] = {base, base, base, base};
        q[1][d1] += 1;
        q[2][d1] += 1;
        q[2][d2] += 1;
        q[3][d2] += 1;
        uint32_t v[4];
        for (int k = 0; k < 4; ++k) v[k] = vertex(q[k]);
        if (side < 0) std::swap(v[1], v[3]);
        s.tri.insert(s.tri.end(), {v[0], v[1], v[2], v[0], v[2], v[3]});
      }
    }
  }
  return s;
}

std::set<Cell> Box(int x0, int y0, int z0, int nx, int ny, int nz) {
  std::set<Cell> cells;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) cells.insert({x0 + i, y0 + j, z0 + k});
  return cells;
}

// The definition, by brute force: on the hull iff no vertex is strictly above the
// triangle's plane and some vertex is strictly below it (which also excludes degenerate
// triangles and the all-coplanar case).
std::vector<uint8_t> BruteForce(const Surface& s) {
  std::set<uint32_t> used(s.tri.begin(), s.tri.end());
  std::vector<uint8_t> out(s.NumTriangles(), 0);
  for (size_t t = 0; t < s.NumTriangles(); ++t) {
    const double* a = &s.pos[3 * s.tri[3 * t]];
    const double* b = &s.pos[3 * s.tri[3 * t + 1]];
    const double* c = &s.pos[3 * s.tri[3 * t + 2]];
    bool above = false, below = false;
    for (uint32_t v : used) {
      const int o = Orient3d(a, b, c, &s.pos[3 * v]);
      above = above || o > 0;
      below = below || o < 0;
    }
    out[t] = !above && below;
  }
  return out;
}

std::vector<uint8_t> Classify(const Surface& s) {
  return TrianglesOnConvexHull(s.pos.data(), s.tri.data(), s.NumTriangles());
}

// Which axis-aligned face of the voxel grid a triangle lies on: (axis, coordinate, side).
struct AxisFace {
  int axis;
  double coord;
  int side;
};
AxisFace FaceOf(const Surface& s, size_t t) {
  const double* p[3];
  for (int k = 0; k < 3; ++k) p[k] = &s.pos[3 * s.tri[3 * t + k]];
  for (int d = 0; d < 3; ++d) {
    if (p[0][d] == p[1][d] && p[1][d] == p[2][d]) {
      const int d1 = (d + 1) % 3, d2 = (d + 2) % 3;
      const double n = (p[1][d1] - p[0][d1]) * (p[2][d2] - p[0][d2]) -
                       (p[1][d2] - p[0][d2]) * (p[2][d1] - p[0][d1]);
      return {d, p[0][d], n > 0 ? 1 : -1};
    }
  }
  ADD_FAILURE() << "triangle not axis aligned";
  return {0, 0, 0};
}

TEST(ConvexHullTest, EmptyInput) {
  EXPECT_TRUE(TrianglesOnConvexHull(nullptr, nullptr, 0).empty());
}

TEST(ConvexHullTest, GridBoxBoundaryAllOnHull) {
  const Surface s = VoxelSurface(Box(0, 0, 0, 6, 5, 4));
  ASSERT_EQ(s.NumTriangles(), size_t(2 * 2 * (6 * 5 + 5 * 4 + 6 * 4)));
  ResetPredicateStats();
  const std::vector<uint8_t> on = Classify(s);
  for (size_t t = 0; t < on.size(); ++t) EXPECT_EQ(on[t], 1) << "triangle " << t;
  // Coplanar tiles are decided exactly.
  EXPECT_GT(GetPredicateStats().orient3d_exact, 0u);
}

TEST(ConvexHullTest, ReversedTrianglesOnHullPlanesAreNot) {
  Surface s = VoxelSurface(Box(0, 0, 0, 3, 3, 3));
  const size_t n = s.NumTriangles();
  for (size_t t = 0; t < n; ++t) {  // add every triangle again, facing inward
    s.tri.insert(s.tri.end(), {s.tri[3 * t], s.tri[3 * t + 2], s.tri[3 * t + 1]});
  }
  const std::vector<uint8_t> on = Classify(s);
  for (size_t t = 0; t < n; ++t) {
    EXPECT_EQ(on[t], 1) << t;
    EXPECT_EQ(on[n + t], 0) << t;
  }
}

TEST(ConvexHullTest, BoxWithCavity) {
  std::set<Cell> cells = Box(0, 0, 0, 5, 5, 5);
  for (const Cell& c : Box(1, 1, 2, 2, 3, 2)) cells.erase(c);
  const Surface s = VoxelSurface(cells);
  const std::vector<uint8_t> on = Classify(s);
  int outer = 0, inner = 0;
  for (size_t t = 0; t < on.size(); ++t) {
    const AxisFace f = FaceOf(s, t);
    const bool is_outer = f.coord == (f.side > 0 ? 5 : 0);
    outer += is_outer;
    inner += !is_outer;
    EXPECT_EQ(on[t], is_outer ? 1 : 0) << t;
  }
  EXPECT_EQ(outer, 6 * 25 * 2);
  EXPECT_GT(inner, 0);
  EXPECT_EQ(on, BruteForce(s));
}

TEST(ConvexHullTest, LShapedSolid) {
  // An L in the xy plane: [0,4]x[0,2] plus [0,2]x[2,4], extruded to z in [0,3].
  std::set<Cell> cells = Box(0, 0, 0, 4, 2, 3);
  for (const Cell& c : Box(0, 2, 0, 2, 2, 3)) cells.insert(c);
  const Surface s = VoxelSurface(cells);
  const std::vector<uint8_t> on = Classify(s);
  int concave = 0;
  for (size_t t = 0; t < on.size(); ++t) {
    const AxisFace f = FaceOf(s, t);
    // The concave faces: x = 2 facing +x above y = 2, and y = 2 facing +y right of x = 2.
    const bool is_concave =
        (f.axis == 0 && f.coord == 2 && f.side > 0) || (f.axis == 1 && f.coord == 2 && f.side > 0);
    concave += is_concave;
    EXPECT_EQ(on[t], is_concave ? 0 : 1) << t;
  }
  EXPECT_EQ(concave, 2 * (2 * 3) * 2);
  EXPECT_EQ(on, BruteForce(s));
}

TEST(ConvexHullTest, TwoDisjointCubes) {
  std::set<Cell> cells = Box(0, 0, 0, 2, 2, 2);
  for (const Cell& c : Box(4, 0, 0, 2, 2, 2)) cells.insert(c);
  const Surface s = VoxelSurface(cells);
  const std::vector<uint8_t> on = Classify(s);
  for (size_t t = 0; t < on.size(); ++t) {
    const AxisFace f = FaceOf(s, t);
    const bool facing = f.axis == 0 && (f.coord == 2 || f.coord == 4);
    EXPECT_EQ(on[t], facing ? 0 : 1) << t;
  }
  EXPECT_EQ(on, BruteForce(s));
}

// Far from the origin and tiny: the float normal of a tile is still fine, but every plane
// test is exact. A per-axis monotone map keeps axis-aligned faces planar.
TEST(ConvexHullTest, OffsetAndScaledCube) {
  Surface s = VoxelSurface(Box(0, 0, 0, 4, 4, 4));
  for (double& x : s.pos) x = 1e6 + x * 1e-6;
  const std::vector<uint8_t> on = Classify(s);
  for (size_t t = 0; t < on.size(); ++t) EXPECT_EQ(on[t], 1) << t;
  EXPECT_EQ(on, BruteForce(s));
}

// The octahedron |x| + |y| + |z| = k with every face tiled by k^2 integer triangles:
// slanted hull planes with many coplanar tiles.
Surface TiledOctahedron(int k) {
  Surface s;
  std::map<Cell, uint32_t> index;
  auto vertex = [&](const Cell& p) {
    auto [it, inserted] = index.emplace(p, uint32_t(index.size()));
    if (inserted) s.pos.insert(s.pos.end(), {double(p[0]), double(p[1]), double(p[2])});
    return it->second;
  };
  for (int sx : {-1, 1})
    for (int sy : {-1, 1})
      for (int sz : {-1, 1}) {
        // Face x + y + z = k (signs applied): grid point (i, j) -> (i, j, k - i - j).
        auto point = [&](int i, int j) { return vertex({sx * i, sy * j, sz * (k - i - j)}); };
        const bool flip = sx * sy * sz < 0;  // a reflection reverses orientation
        auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
          if (flip) std::swap(b, c);
          s.tri.insert(s.tri.end(), {a, b, c});
        };
        for (int i = 0; i < k; ++i)
          for (int j = 0; i + j < k; ++j) {
            // For (sx,sy,sz) = +: (i,j) -> (i+1,j) -> (i,j+1) has normal (1,1,1).
            add(point(i, j), point(i + 1, j), point(i, j + 1));
            if (i + j + 1 < k) add(point(i + 1, j), point(i + 1, j + 1), point(i, j + 1));
          }
      }
  return s;
}

TEST(ConvexHullTest, TiledOctahedronAllOnHull) {
  const Surface s = TiledOctahedron(6);
  ASSERT_EQ(s.NumTriangles(), size_t(8 * 36));
  const std::vector<uint8_t> on = Classify(s);
  for (size_t t = 0; t < on.size(); ++t) EXPECT_EQ(on[t], 1) << t;
  EXPECT_EQ(on, BruteForce(s));
}

TEST(ConvexHullTest, OctahedronFarFromOriginMatchesBruteForce) {
  Surface s = TiledOctahedron(4);
  for (size_t i = 0; i < s.pos.size(); ++i) s.pos[i] += i % 3 == 1 ? -3e6 : 1e6;  // exact
  const std::vector<uint8_t> on = Classify(s);
  for (size_t t = 0; t < on.size(); ++t) EXPECT_EQ(on[t], 1) << t;
  EXPECT_EQ(on, BruteForce(s));
}

// Float coordinates that are not on a grid: a box whose face points are moved within
// their face plane by random non-dyadic amounts (the plane coordinate stays exact, so
// the tiles stay exactly coplanar, but coordinate differences are inexact).
TEST(ConvexHullTest, JitteredBoxMatchesBruteForce) {
  Surface s = VoxelSurface(Box(0, 0, 0, 4, 3, 3));
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2);
  const double extent[3] = {4, 3, 3};
  for (size_t v = 0; v < s.pos.size() / 3; ++v) {
    for (int k = 0; k < 3; ++k) {
      double& x = s.pos[3 * v + k];
      if (x > 0 && x < extent[k]) x += jitter(rng);
      x *= 0.1;
    }
  }
  const std::vector<uint8_t> on = Classify(s);
  EXPECT_EQ(on, BruteForce(s));
  int ones = 0;
  for (uint8_t x : on) ones += x;
  EXPECT_GT(ones, int(on.size()) * 9 / 10);
}

// Latitude-longitude spheres and cylinders: every quad is planar in exact arithmetic but
// not after rounding, so the hull folds each quad one way or the other and many tests are
// within rounding error of zero.
TEST(ConvexHullTest, LatLongSurfacesMatchBruteForce) {
  for (int shape = 0; shape < 2; ++shape) {
    Surface s;
    const int nu = 24, nv = 12;
    for (int i = 0; i <= nv; ++i) {
      for (int j = 0; j < nu; ++j) {
        const double phi = 2 * M_PI * j / nu;
        if (shape == 0) {
          const double theta = M_PI * (i + 0.5) / (nv + 1);
          s.pos.insert(s.pos.end(), {std::sin(theta) * std::cos(phi),
                                     std::sin(theta) * std::sin(phi), std::cos(theta)});
        } else {
          s.pos.insert(s.pos.end(), {0.7 * std::cos(phi), 0.7 * std::sin(phi), -0.3 * i});
        }
      }
    }
    auto id = [&](int i, int j) { return uint32_t(i * nu + (j % nu)); };
    for (int i = 0; i < nv; ++i) {
      for (int j = 0; j < nu; ++j) {
        s.tri.insert(s.tri.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        s.tri.insert(s.tri.end(), {id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      }
    }
    // Caps: fans around the first vertex of the top and bottom rings, facing out.
    for (int j = 1; j + 1 < nu; ++j) {
      s.tri.insert(s.tri.end(), {id(0, 0), id(0, j), id(0, j + 1)});
      s.tri.insert(s.tri.end(), {id(nv, 0), id(nv, j + 1), id(nv, j)});
    }
    const std::vector<uint8_t> on = Classify(s);
    const std::vector<uint8_t> ref = BruteForce(s);
    EXPECT_EQ(on, ref) << "shape " << shape;
    int ones = 0;
    for (uint8_t x : ref) ones += x;
    // The cylinder's quads are exactly planar (their vertical edges share x and y) and so
    // are its caps (one z each): all of it is on the hull.
    if (shape == 1) {
      EXPECT_EQ(ones, int(on.size()));
    }
    EXPECT_GT(ones, int(on.size()) / 2) << "shape " << shape;
  }
}

TEST(ConvexHullTest, AllCoplanarGivesZeros) {
  Surface s;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) s.pos.insert(s.pos.end(), {double(i), double(j), 2.0});
  for (uint32_t i = 0; i < 3; ++i)
    for (uint32_t j = 0; j < 3; ++j) {
      const uint32_t v = 4 * i + j;
      s.tri.insert(s.tri.end(), {v, v + 4, v + 5, v, v + 5, v + 1});
      s.tri.insert(s.tri.end(), {v, v + 5, v + 4});
    }
  const std::vector<uint8_t> on = Classify(s);
  ASSERT_EQ(on.size(), s.NumTriangles());
  for (uint8_t x : on) EXPECT_EQ(x, 0);
}

TEST(ConvexHullTest, DegenerateTrianglesAreNotOnHull) {
  Surface s = VoxelSurface(Box(0, 0, 0, 2, 2, 2));
  // Find the vertices (0,0,0), (1,0,0), (2,0,0): collinear, on the hull plane y = 0.
  auto find = [&](double x, double y, double z) {
    for (uint32_t v = 0; v < s.pos.size() / 3; ++v)
      if (s.pos[3 * v] == x && s.pos[3 * v + 1] == y && s.pos[3 * v + 2] == z) return v;
    ADD_FAILURE();
    return 0u;
  };
  const uint32_t a = find(0, 0, 0), b = find(1, 0, 0), c = find(2, 0, 0);
  const size_t n = s.NumTriangles();
  s.tri.insert(s.tri.end(), {a, b, c, a, a, b, c, c, c});
  const std::vector<uint8_t> on = Classify(s);
  EXPECT_EQ(on[n], 0);
  EXPECT_EQ(on[n + 1], 0);
  EXPECT_EQ(on[n + 2], 0);
  EXPECT_EQ(on, BruteForce(s));
}

// Positions not referenced by any triangle do not take part in the hull.
TEST(ConvexHullTest, UnreferencedPositionsIgnored) {
  Surface s = VoxelSurface(Box(0, 0, 0, 2, 2, 2));
  const uint32_t n = uint32_t(s.pos.size() / 3);
  Surface shifted;
  shifted.pos.insert(shifted.pos.end(), {100, 100, 100});  // index 0, unused
  shifted.pos.insert(shifted.pos.end(), s.pos.begin(), s.pos.end());
  for (uint32_t v : s.tri) shifted.tri.push_back(v + 1);
  ASSERT_EQ(shifted.pos.size() / 3, n + 1);
  for (uint8_t x : Classify(shifted)) EXPECT_EQ(x, 1);
}

// One vertex of a tiled box face pushed out by one ulp: the tiles around it leave the old
// plane, and the decision must follow the exact geometry.
TEST(ConvexHullTest, OneUlpBumpMatchesBruteForce) {
  for (int dir : {1, -1}) {
    Surface s = VoxelSurface(Box(0, 0, 0, 3, 3, 3));
    for (uint32_t v = 0; v < s.pos.size() / 3; ++v) {
      double* p = &s.pos[3 * v];
      if (p[0] == 3 && p[1] == 1 && p[2] == 2) p[0] = std::nextafter(3.0, dir > 0 ? 4.0 : 2.0);
    }
    const std::vector<uint8_t> on = Classify(s);
    const std::vector<uint8_t> ref = BruteForce(s);
    EXPECT_EQ(on, ref) << "direction " << dir;
    int zeros = 0;
    for (uint8_t x : ref) zeros += x == 0;
    EXPECT_GT(zeros, 0);  // pushed out: the rest of the face is below the new planes;
                          // pushed in: the dented tiles are not on the hull
  }
}

// Random voxel solids on a small grid (non-convex, often with several components) and
// random triangle soups on grid points: both against the brute-force definition.
TEST(ConvexHullTest, RandomVoxelSolidsMatchBruteForce) {
  std::mt19937 rng(17);
  size_t ones = 0, zeros = 0;
  for (int iter = 0; iter < 40; ++iter) {
    std::set<Cell> cells;
    std::bernoulli_distribution keep(iter % 2 ? 0.3 : 0.7);
    for (const Cell& c : Box(0, 0, 0, 4, 3, 3))
      if (keep(rng)) cells.insert(c);
    if (cells.empty()) continue;
    const Surface s = VoxelSurface(cells);
    const std::vector<uint8_t> on = Classify(s);
    ASSERT_EQ(on, BruteForce(s)) << "iteration " << iter;
    for (uint8_t x : on) (x ? ones : zeros) += 1;
  }
  EXPECT_GT(ones, 100u);
  EXPECT_GT(zeros, 100u);
}

TEST(ConvexHullTest, RandomTriangleSoupsMatchBruteForce) {
  std::mt19937 rng(23);
  size_t ones = 0;
  for (int iter = 0; iter < 60; ++iter) {
    Surface s;
    const int n = 12 + iter % 30;
    std::uniform_int_distribution<int> coord(0, iter % 3 == 0 ? 2 : 5);
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) s.pos.push_back(coord(rng));
    std::uniform_int_distribution<uint32_t> vert(0, uint32_t(n - 1));
    for (int t = 0; t < 200; ++t) {
      const uint32_t a = vert(rng);
      uint32_t b = vert(rng), c = vert(rng);
      // Bias towards triangles on a bounding-box face so that some are on the hull.
      if (t % 2 == 0) {
        const int d = t % 6 / 2;
        for (int tries = 0; tries < 50 && s.pos[3 * b + d] != s.pos[3 * a + d]; ++tries)
          b = vert(rng);
        for (int tries = 0; tries < 50 && s.pos[3 * c + d] != s.pos[3 * a + d]; ++tries)
          c = vert(rng);
      }
      s.tri.insert(s.tri.end(), {a, b, c});
    }
    const std::vector<uint8_t> on = Classify(s);
    ASSERT_EQ(on, BruteForce(s)) << "iteration " << iter;
    for (uint8_t x : on) ones += x;
  }
  EXPECT_GT(ones, 200u);
}

// Points in general position (random, float coordinates, on and inside a sphere), with
// the brute-force hull triangles in both orientations plus random triangles.
TEST(ConvexHullTest, RandomSpherePointsMatchBruteForce) {
  std::mt19937 rng(31);
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> radius(0.2, 1.0);
  for (int iter = 0; iter < 4; ++iter) {
    Surface s;
    const uint32_t n = 32;
    for (uint32_t i = 0; i < n; ++i) {
      double p[3] = {gauss(rng), gauss(rng), gauss(rng)};
      const double r =
          (i % 3 ? 1.0 : radius(rng)) / std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
      s.pos.insert(s.pos.end(), {p[0] * r, p[1] * r, p[2] * r});
    }
    for (uint32_t a = 0; a < n; ++a)
      for (uint32_t b = a + 1; b < n; ++b)
        for (uint32_t c = b + 1; c < n; ++c) {
          int above = 0, below = 0;
          for (uint32_t p = 0; p < n; ++p) {
            const int o = Orient3d(&s.pos[3 * a], &s.pos[3 * b], &s.pos[3 * c], &s.pos[3 * p]);
            above += o > 0;
            below += o < 0;
          }
          if (above == 0) s.tri.insert(s.tri.end(), {a, b, c});
          if (below == 0) s.tri.insert(s.tri.end(), {a, c, b});
          if ((a + b + c) % 97 == 0) s.tri.insert(s.tri.end(), {b, a, c});
        }
    const std::vector<uint8_t> on = Classify(s);
    const std::vector<uint8_t> ref = BruteForce(s);
    ASSERT_EQ(on, ref) << "iteration " << iter;
    int hull = 0;
    for (uint8_t x : ref) hull += x;
    EXPECT_GE(hull, 4);
  }
}

// A real mesh's boundary (SPX, nonconvex, with a degenerate first cell) against the
// definition.
TEST(ConvexHullTest, SpxBoundaryMatchesBruteForce) {
  Result<TetMesh> mesh = LoadMesh(test::SharedMesh("spx.inp"));
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  Result<Topology> topo = BuildTopology(mesh.value());
  ASSERT_TRUE(topo.ok()) << topo.message();
  Surface s;
  s.pos = mesh->positions;
  for (uint32_t f : topo->boundary_facets) {
    const std::array<uint32_t, 3> v = FacetVertices(mesh.value(), f);
    s.tri.insert(s.tri.end(), v.begin(), v.end());
  }
  ASSERT_GT(s.NumTriangles(), 1000u);
  const std::vector<uint8_t> on = Classify(s);
  const std::vector<uint8_t> ref = BruteForce(s);
  EXPECT_EQ(on, ref);
  int ones = 0;
  for (uint8_t x : ref) ones += x;
  EXPECT_GT(ones, 100);
  EXPECT_LT(ones, int(on.size()));
}

}  // namespace
}  // namespace xmpvo
