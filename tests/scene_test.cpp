// SPDX-License-Identifier: Apache-2.0
#include "engine/scene/scene.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace xmpvo {
namespace {

// Union-find over indices.
struct Dsu {
  std::vector<uint32_t> parent;
  explicit Dsu(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t Find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void Union(uint32_t a, uint32_t b) { parent[Find(a)] = Find(b); }
};

using Face = std::array<uint32_t, 3>;

const double* Pos(const RawMesh& m, uint32_t v) { return &m.positions[3 * size_t{v}]; }

// det[b-a, c-a, d-a], the tests' own (the engine's goes through Orient3d).
double Det(const double* a, const double* b, const double* c, const double* d) {
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
         u[2] * (v[0] * w[1] - v[1] * w[0]);
}

double Dist(const double* a, const double* b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

struct Analysis {
  bool indices_ok = true;
  uint64_t overshared_faces = 0;  // faces in 3 or more tets
  uint64_t bad_tets = 0;          // non-positive or relatively tiny volume
  uint64_t duplicate_vertices = 0;
  uint64_t unused_vertices = 0;
  std::vector<Face> boundary;       // faces of exactly one tet
  std::vector<uint32_t> component;  // per tet: its component's root
  int components = 0;
};

Analysis Analyze(const RawMesh& m) {
  Analysis a;
  const uint32_t nt = static_cast<uint32_t>(m.num_tets());
  const uint64_t nv = m.num_vertices();
  std::vector<bool> used(nv, false);
  for (uint32_t v : m.tets) {
    if (v >= nv) {
      a.indices_ok = false;
      return a;
    }
    used[v] = true;
  }
  a.unused_vertices = static_cast<uint64_t>(std::count(used.begin(), used.end(), false));

  // Volume relative to the tet's bounding box: rules out inverted tets and flat ones in any
  // direction, while allowing the graded scene's long thin (axis-aligned) cells.
  for (uint32_t t = 0; t < nt; ++t) {
    const uint32_t* q = &m.tets[4 * size_t{t}];
    double box = 1;
    for (int ax = 0; ax < 3; ++ax) {
      double lo = Pos(m, q[0])[ax], hi = lo;
      for (int i = 1; i < 4; ++i)
        lo = std::min(lo, Pos(m, q[i])[ax]), hi = std::max(hi, Pos(m, q[i])[ax]);
      box *= hi - lo;
    }
    const double det = Det(Pos(m, q[0]), Pos(m, q[1]), Pos(m, q[2]), Pos(m, q[3]));
    if (!(det > 1e-3 * box)) ++a.bad_tets;
  }

  std::vector<std::array<double, 3>> points(nv);
  for (uint64_t v = 0; v < nv; ++v)
    points[v] = {m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]};
  std::sort(points.begin(), points.end());
  for (uint64_t v = 1; v < nv; ++v) a.duplicate_vertices += points[v] == points[v - 1];

  std::vector<std::pair<Face, uint32_t>> faces;
  faces.reserve(4 * size_t{nt});
  for (uint32_t t = 0; t < nt; ++t) {
    const uint32_t* q = &m.tets[4 * size_t{t}];
    for (int skip = 0; skip < 4; ++skip) {
      Face f;
      int k = 0;
      for (int i = 0; i < 4; ++i)
        if (i != skip) f[k++] = q[i];
      std::sort(f.begin(), f.end());
      faces.emplace_back(f, t);
    }
  }
  std::sort(faces.begin(), faces.end());
  Dsu dsu(nt);
  for (size_t i = 0; i < faces.size();) {
    size_t j = i + 1;
    while (j < faces.size() && faces[j].first == faces[i].first) ++j;
    if (j - i == 1) a.boundary.push_back(faces[i].first);
    if (j - i == 2) dsu.Union(faces[i].second, faces[i + 1].second);
    if (j - i >= 3) ++a.overshared_faces;
    i = j;
  }
  a.component.resize(nt);
  std::set<uint32_t> roots;
  for (uint32_t t = 0; t < nt; ++t) roots.insert(a.component[t] = dsu.Find(t));
  a.components = static_cast<int>(roots.size());
  return a;
}

void ExpectValid(const RawMesh& m, const Analysis& a) {
  ASSERT_TRUE(a.indices_ok) << m.source;
  EXPECT_GT(m.num_tets(), 0u) << m.source;
  EXPECT_EQ(a.overshared_faces, 0u) << m.source;
  EXPECT_EQ(a.bad_tets, 0u) << m.source;
  EXPECT_EQ(a.duplicate_vertices, 0u) << m.source;
  EXPECT_EQ(a.unused_vertices, 0u) << m.source;
  EXPECT_EQ(m.hexahedra + m.wedges + m.pyramids + m.other_volume_cells, 0u);
  const ScalarField* field = nullptr;
  for (const ScalarField& f : m.fields)
    if (f.name == "scalar") field = &f;
  ASSERT_NE(field, nullptr) << m.source;
  ASSERT_EQ(field->values.size(), m.num_vertices()) << m.source;
  float lo = field->values[0], hi = field->values[0];
  for (float v : field->values) {
    ASSERT_TRUE(std::isfinite(v)) << m.source;
    lo = std::min(lo, v), hi = std::max(hi, v);
  }
  EXPECT_GT(hi - lo, 0.1f) << m.source << ": the scalar field should vary";
}

RawMesh Make(const std::string& spec) {
  Result<RawMesh> r = MakeScene(spec);
  EXPECT_TRUE(r.ok()) << spec << ": " << r.message();
  if (!r.ok()) return RawMesh{};
  EXPECT_EQ(r->source, "builtin:" + spec);
  return std::move(r).value();
}

void Bounds(const RawMesh& m, double lo[3], double hi[3]) {
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = m.positions[a];
  for (size_t i = 0; i < m.positions.size(); i += 3)
    for (int a = 0; a < 3; ++a)
      lo[a] = std::min(lo[a], m.positions[i + a]), hi[a] = std::max(hi[a], m.positions[i + a]);
}

// Boundary faces not lying in a face plane of the bounding box.
std::vector<Face> InnerBoundary(const RawMesh& m, const Analysis& a) {
  double lo[3], hi[3];
  Bounds(m, lo, hi);
  std::vector<Face> inner;
  for (const Face& f : a.boundary) {
    bool on_box = false;
    for (int ax = 0; ax < 3; ++ax)
      for (double plane : {lo[ax], hi[ax]}) {
        bool all = true;
        for (uint32_t v : f) all = all && Pos(m, v)[ax] == plane;
        on_box = on_box || all;
      }
    if (!on_box) inner.push_back(f);
  }
  return inner;
}

// How many pieces `faces` make when faces sharing an edge are joined.
int SurfacePieces(const std::vector<Face>& faces) {
  Dsu dsu(faces.size());
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> edge_owner;
  for (uint32_t i = 0; i < faces.size(); ++i)
    for (int e = 0; e < 3; ++e) {
      const std::pair<uint32_t, uint32_t> edge{faces[i][e], faces[i][(e + 1) % 3]};
      auto [it, fresh] = edge_owner.emplace(std::minmax(edge.first, edge.second), i);
      if (!fresh) dsu.Union(i, it->second);
    }
  std::set<uint32_t> roots;
  for (uint32_t i = 0; i < faces.size(); ++i) roots.insert(dsu.Find(i));
  return static_cast<int>(roots.size());
}

int ExpectedComponents(const std::string& name) {
  if (name == "islands") return 5;
  if (name == "rings") return 3;
  return 1;
}

TEST(SceneTest, ListsAllScenes) {
  std::vector<std::string> names;
  for (const SceneInfo& s : ListScenes()) {
    names.push_back(s.name);
    EXPECT_FALSE(s.description.empty()) << s.name;
    EXPECT_EQ(s.description.find('\n'), std::string::npos) << s.name;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"box", "cheese", "islands", "rings", "graded", "cycle",
                                             "slivers", "intersecting"}));
}

TEST(SceneTest, GridScenesAreValidAndNearTheTarget) {
  for (const char* name : {"box", "cheese", "islands", "rings", "graded"})
    for (uint64_t cells : {1000, 2000, 7000, 20000}) {
      const std::string spec = std::string(name) + ",cells=" + std::to_string(cells);
      const RawMesh m = Make(spec);
      const Analysis a = Analyze(m);
      ExpectValid(m, a);
      EXPECT_NEAR(static_cast<double>(m.num_tets()), static_cast<double>(cells),
                  0.25 * static_cast<double>(cells))
          << spec;
      EXPECT_EQ(a.components, ExpectedComponents(name)) << spec;
    }
}

TEST(SceneTest, FinishMeshKeepsEveryTetAsIs) {
  for (const char* spec : {"box,cells=3000", "cheese,cells=8000", "islands,cells=3000",
                           "rings,cells=3000", "graded,cells=3000", "cycle,cells=30"}) {
    const RawMesh raw = Make(spec);
    Result<TetMesh> mesh = FinishMesh(raw);
    ASSERT_TRUE(mesh.ok()) << spec << ": " << mesh.message();
    EXPECT_EQ(mesh->num_tets(), raw.num_tets()) << spec;
    EXPECT_EQ(mesh->reoriented_cells, 0u) << spec << ": tets should come positively oriented";
    EXPECT_TRUE(mesh->degenerate_cells.empty()) << spec;
    EXPECT_EQ(mesh->source, "builtin:" + std::string(spec));
  }
}

TEST(SceneTest, DefaultSizeIsAHundredThousand) {
  const RawMesh m = Make("box");
  EXPECT_NEAR(static_cast<double>(m.num_tets()), 1e5, 2.5e4);
}

TEST(SceneTest, CellsAcceptsSuffixes) {
  const RawMesh a = Make("box,cells=20k");
  const RawMesh b = Make("box,cells=20000");
  EXPECT_EQ(a.tets, b.tets);
  const RawMesh c = Make("box,cells=0.0015M");
  const RawMesh d = Make("box,cells=1.5k");
  const RawMesh e = Make("box,cells=1500");
  EXPECT_EQ(c.tets, e.tets);
  EXPECT_EQ(d.tets, e.tets);
}

TEST(SceneTest, BoxIsIntegralAndConvex) {
  const RawMesh m = Make("box,cells=6000");
  for (double x : m.positions) EXPECT_EQ(x, std::floor(x));
  const Analysis a = Analyze(m);
  ExpectValid(m, a);
  // Every boundary face lies on the box: nothing but the hull.
  EXPECT_TRUE(InnerBoundary(m, a).empty());
  double lo[3], hi[3];
  Bounds(m, lo, hi);
  for (int ax = 0; ax < 3; ++ax) EXPECT_EQ(lo[ax], 0);
  EXPECT_EQ(m.num_tets(), 6 * static_cast<uint64_t>(hi[0] * hi[1] * hi[2]));
  EXPECT_EQ(m.num_vertices(), static_cast<uint64_t>((hi[0] + 1) * (hi[1] + 1) * (hi[2] + 1)));
}

TEST(SceneTest, CheeseCavitiesAreEnclosedAndDisjoint) {
  for (uint64_t seed : {1, 2, 3, 4}) {
    const std::string spec = "cheese,cells=20000,seed=" + std::to_string(seed);
    const RawMesh m = Make(spec);
    const Analysis a = Analyze(m);
    ExpectValid(m, a);
    EXPECT_EQ(a.components, 1) << spec;
    for (double x : m.positions) EXPECT_EQ(x, std::floor(x));
    // Each cavity is one closed surface away from the box.
    const std::vector<Face> inner = InnerBoundary(m, a);
    EXPECT_EQ(SurfacePieces(inner), 8) << spec;
    double lo[3], hi[3];
    Bounds(m, lo, hi);
    for (const Face& f : inner)
      for (uint32_t v : f)
        for (int ax = 0; ax < 3; ++ax) {
          EXPECT_GT(Pos(m, v)[ax], lo[ax]) << spec;
          EXPECT_LT(Pos(m, v)[ax], hi[ax]) << spec;
        }
  }
  const RawMesh few = Make("cheese,cells=20000,holes=3,seed=9");
  EXPECT_EQ(SurfacePieces(InnerBoundary(few, Analyze(few))), 3);
}

TEST(SceneTest, CheeseFallsBackToOneHoleWhenSmall) {
  const RawMesh m = Make("cheese,cells=2000");
  const Analysis a = Analyze(m);
  ExpectValid(m, a);
  EXPECT_EQ(SurfacePieces(InnerBoundary(m, a)), 1);
}

TEST(SceneTest, SeedsAreDeterministicAndMatter) {
  for (const char* name : {"cheese", "islands"}) {
    const std::string spec = std::string(name) + ",cells=20000,seed=";
    const RawMesh a = Make(spec + "7"), b = Make(spec + "7"), c = Make(spec + "8");
    EXPECT_EQ(a.positions, b.positions) << name;
    EXPECT_EQ(a.tets, b.tets) << name;
    EXPECT_EQ(a.fields[0].values, b.fields[0].values) << name;
    EXPECT_TRUE(a.positions != c.positions || a.tets != c.tets) << name;
  }
}

TEST(SceneTest, IslandsAreSeparateComponents) {
  for (int k : {1, 2, 7})
    for (uint64_t seed : {0, 5}) {
      const std::string spec =
          "islands,cells=15000,islands=" + std::to_string(k) + ",seed=" + std::to_string(seed);
      const RawMesh m = Make(spec);
      const Analysis a = Analyze(m);
      ExpectValid(m, a);
      EXPECT_EQ(a.components, k) << spec;
      EXPECT_NEAR(static_cast<double>(m.num_tets()), 15000, 0.25 * 15000) << spec;
    }
}

TEST(SceneTest, RingsAreLinkedAndApart) {
  for (int k : {2, 4}) {
    const std::string spec = "rings,cells=12000,rings=" + std::to_string(k);
    const RawMesh m = Make(spec);
    const Analysis a = Analyze(m);
    ExpectValid(m, a);
    ASSERT_EQ(a.components, k) << spec;
    // Vertices per ring, rings in tet order.
    std::vector<int> ring_of_vertex(m.num_vertices(), -1);
    std::map<uint32_t, int> ring_of_root;
    for (uint32_t t = 0; t < m.num_tets(); ++t) {
      const int ring = ring_of_root.emplace(a.component[t], ring_of_root.size()).first->second;
      for (int q = 0; q < 4; ++q) ring_of_vertex[m.tets[4 * size_t{t} + q]] = ring;
    }
    // Rings stay 2 grid cells apart; a cell is no wider than the mesh's longest edge, nor
    // (in the tube's cross-section) than the tube radius 1.
    double longest = 0;
    for (size_t t = 0; t < m.num_tets(); ++t)
      for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) {
          const double* p = Pos(m, m.tets[4 * t + i]);
          const double* q = Pos(m, m.tets[4 * t + j]);
          longest = std::max(longest, Dist(p, q));
        }
    double gap = 1e300;
    for (uint32_t v = 0; v < m.num_vertices(); ++v)
      for (uint32_t w = v + 1; w < m.num_vertices(); ++w)
        if (ring_of_vertex[v] != ring_of_vertex[w]) gap = std::min(gap, Dist(Pos(m, v), Pos(m, w)));
    EXPECT_GE(gap, 2 * std::min(longest, 1.0)) << spec;
    // Linked: each ring has vertices of its neighbour near its own plane inside its hole.
    for (int r = 0; r + 1 < k; ++r) {
      double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
      for (uint32_t v = 0; v < m.num_vertices(); ++v)
        if (ring_of_vertex[v] == r)
          for (int ax = 0; ax < 3; ++ax)
            lo[ax] = std::min(lo[ax], Pos(m, v)[ax]), hi[ax] = std::max(hi[ax], Pos(m, v)[ax]);
      int flat = 0;  // the axis normal to ring r's plane
      for (int ax = 1; ax < 3; ++ax)
        if (hi[ax] - lo[ax] < hi[flat] - lo[flat]) flat = ax;
      int through = 0;
      for (uint32_t v = 0; v < m.num_vertices(); ++v) {
        if (ring_of_vertex[v] == r) continue;
        const double* p = Pos(m, v);
        double r2 = 0;
        for (int ax = 0; ax < 3; ++ax) {
          const double c = (lo[ax] + hi[ax]) / 2;
          if (ax != flat) r2 += (p[ax] - c) * (p[ax] - c);
        }
        if (std::abs(p[flat] - (lo[flat] + hi[flat]) / 2) < 0.5 && r2 < 5.0 * 5.0) ++through;
      }
      EXPECT_GT(through, 0) << spec << ": ring " << r;
    }
  }
}

TEST(SceneTest, GradedClustersFineCellsAtTheCavity) {
  const RawMesh m = Make("graded,cells=20000");
  const Analysis a = Analyze(m);
  ExpectValid(m, a);
  EXPECT_EQ(a.components, 1);
  const std::vector<Face> inner = InnerBoundary(m, a);
  ASSERT_FALSE(inner.empty());
  EXPECT_EQ(SurfacePieces(inner), 1);
  double lo[3], hi[3];
  Bounds(m, lo, hi);
  const double size = hi[0] - lo[0];
  auto longest_edge = [&](const Face& f) {
    return std::max({Dist(Pos(m, f[0]), Pos(m, f[1])), Dist(Pos(m, f[1]), Pos(m, f[2])),
                     Dist(Pos(m, f[0]), Pos(m, f[2]))});
  };
  // The cavity is small and central, and its facets are far finer than most of the hull's
  // (per-axis grading makes the hull fine only along its centre lines).
  double inner_edge = 0;
  std::vector<double> hull_edges;
  for (const Face& f : inner) {
    inner_edge = std::max(inner_edge, longest_edge(f));
    for (uint32_t v : f)
      for (int ax = 0; ax < 3; ++ax)
        EXPECT_LT(std::abs(Pos(m, v)[ax] - (lo[ax] + hi[ax]) / 2), 0.05 * size);
  }
  const std::set<Face> inner_set(inner.begin(), inner.end());
  for (const Face& f : a.boundary)
    if (!inner_set.count(f)) hull_edges.push_back(longest_edge(f));
  std::sort(hull_edges.begin(), hull_edges.end());
  EXPECT_LT(5 * inner_edge, hull_edges[hull_edges.size() / 2]);
  // ratio=1 is a plain box with a cavity.
  const RawMesh flat = Make("graded,cells=5000,ratio=1");
  ExpectValid(flat, Analyze(flat));
}

// Ray-tet clipping: the interval [t0, t1] of o + t d inside tet q (positively oriented).
bool RayTet(const RawMesh& m, uint32_t tet, const double o[3], const double d[3], double* t0,
            double* t1) {
  const uint32_t* q = &m.tets[4 * size_t{tet}];
  // Face f opposite vertex f, ordered so that vertex f is on its positive side.
  static constexpr int kFace[4][3] = {{1, 3, 2}, {0, 2, 3}, {0, 3, 1}, {0, 1, 2}};
  *t0 = 0, *t1 = 1e300;
  for (int f = 0; f < 4; ++f) {
    const double* a = Pos(m, q[kFace[f][0]]);
    const double* b = Pos(m, q[kFace[f][1]]);
    const double* c = Pos(m, q[kFace[f][2]]);
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    // Inward normal: the opposite vertex is on the positive side of (a, b, c).
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
    const double s = n[0] * (o[0] - a[0]) + n[1] * (o[1] - a[1]) + n[2] * (o[2] - a[2]);
    const double r = n[0] * d[0] + n[1] * d[1] + n[2] * d[2];
    if (r == 0) {
      if (s < 0) return false;
    } else if (r > 0) {
      *t0 = std::max(*t0, -s / r);
    } else {
      *t1 = std::min(*t1, -s / r);
    }
  }
  return *t0 < *t1;
}

// Separating-axis test for two tets: face normals and edge-pair cross products.
bool TetsDisjoint(const RawMesh& m, uint32_t s, uint32_t t) {
  const uint32_t* p = &m.tets[4 * size_t{s}];
  const uint32_t* q = &m.tets[4 * size_t{t}];
  auto edges = [&](const uint32_t* w) {
    std::vector<std::array<double, 3>> e;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j)
        e.push_back({Pos(m, w[j])[0] - Pos(m, w[i])[0], Pos(m, w[j])[1] - Pos(m, w[i])[1],
                     Pos(m, w[j])[2] - Pos(m, w[i])[2]});
    return e;
  };
  auto cross = [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
    return std::array<double, 3>{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                                 a[0] * b[1] - a[1] * b[0]};
  };
  std::vector<std::array<double, 3>> ep = edges(p), eq = edges(q), axes;
  for (const auto* e : {&ep, &eq})
    for (size_t i = 0; i < e->size(); ++i)
      for (size_t j = i + 1; j < e->size(); ++j) axes.push_back(cross((*e)[i], (*e)[j]));
  for (const auto& a : ep)
    for (const auto& b : eq) axes.push_back(cross(a, b));
  for (const auto& axis : axes) {
    double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
    for (int side = 0; side < 2; ++side)
      for (int i = 0; i < 4; ++i) {
        const double* x = Pos(m, (side ? q : p)[i]);
        const double dot = axis[0] * x[0] + axis[1] * x[1] + axis[2] * x[2];
        lo[side] = std::min(lo[side], dot), hi[side] = std::max(hi[side], dot);
      }
    if (hi[0] < lo[1] || hi[1] < lo[0]) return true;
  }
  return false;
}

TEST(SceneTest, CycleHasACyclicBehindRelationFromAbove) {
  const RawMesh m = Make("cycle");
  const Analysis a = Analyze(m);
  ExpectValid(m, a);
  ASSERT_EQ(m.num_tets(), 3u);
  EXPECT_EQ(a.components, 3);
  for (uint32_t s = 0; s < 3; ++s)
    for (uint32_t t = s + 1; t < 3; ++t) EXPECT_TRUE(TetsDisjoint(m, s, t)) << s << " " << t;
  // From the documented eye, cast rays over the scene; in_front[i][j]: some ray meets
  // tet i wholly before tet j.
  const double eye[3] = {0, 0, 10};
  bool in_front[3][3] = {};
  for (double x = -3; x <= 3; x += 0.02)
    for (double y = -3; y <= 3; y += 0.02) {
      const double d[3] = {x - eye[0], y - eye[1], -eye[2]};
      double t0[3], t1[3];
      bool hit[3];
      for (uint32_t t = 0; t < 3; ++t) hit[t] = RayTet(m, t, eye, d, &t0[t], &t1[t]);
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          if (i != j && hit[i] && hit[j] && t1[i] <= t0[j]) in_front[i][j] = true;
    }
  EXPECT_TRUE(in_front[0][1]);
  EXPECT_TRUE(in_front[1][2]);
  EXPECT_TRUE(in_front[2][0]);
  // And never the other way round: the relation is exactly the 3-cycle.
  EXPECT_FALSE(in_front[1][0]);
  EXPECT_FALSE(in_front[2][1]);
  EXPECT_FALSE(in_front[0][2]);
}

TEST(SceneTest, CycleReplicatesToTheTarget) {
  const RawMesh m = Make("cycle,cells=3000");
  const Analysis a = Analyze(m);
  ExpectValid(m, a);
  EXPECT_EQ(m.num_tets(), 3000u);
  EXPECT_EQ(a.components, 3000);
  EXPECT_EQ(Make("cycle,cells=1").num_tets(), 3u);
}

std::string ErrorOf(const std::string& spec) {
  Result<RawMesh> r = MakeScene(spec);
  EXPECT_FALSE(r.ok()) << spec;
  return r.ok() ? "" : r.message();
}

TEST(SceneTest, BadSpecsAreErrors) {
  EXPECT_EQ(ErrorOf("cheese,cels=10"),
            "builtin:cheese,cels=10: unknown key 'cels' (keys: cells, seed, holes, degenerate, "
            "duplicate, scale, offset)");
  EXPECT_EQ(ErrorOf("cheesy"),
            "builtin:cheesy: unknown scene 'cheesy' (scenes: box, cheese, islands, rings, "
            "graded, cycle, slivers, intersecting)");
  EXPECT_NE(ErrorOf("").find("unknown scene ''"), std::string::npos);
  EXPECT_NE(ErrorOf("box,cells=abc").find("bad value 'abc' for cells"), std::string::npos);
  EXPECT_NE(ErrorOf("box,cells=1.5").find("bad value '1.5'"), std::string::npos);
  EXPECT_NE(ErrorOf("box,cells=1.0005k").find("bad value"), std::string::npos);
  EXPECT_NE(ErrorOf("box,cells=-5").find("bad value"), std::string::npos);
  EXPECT_NE(ErrorOf("box,cells=10").find("out of range (box accepts 1k..64M)"), std::string::npos);
  EXPECT_NE(ErrorOf("box,cells=5000000000").find("out of range"), std::string::npos);
  EXPECT_NE(ErrorOf("box,seed=-1").find("bad value '-1' for seed"), std::string::npos);
  EXPECT_NE(ErrorOf("box,seed=18446744073709551616").find("for seed"), std::string::npos);
  EXPECT_NE(ErrorOf("box,cells").find("expected key=value, got 'cells'"), std::string::npos);
  EXPECT_NE(ErrorOf("box,").find("expected key=value, got ''"), std::string::npos);
  EXPECT_NE(ErrorOf("box,cells=2000,cells=3000").find("given twice"), std::string::npos);
  EXPECT_NE(ErrorOf("box,holes=3")
                .find("unknown key 'holes' (keys: cells, seed, degenerate, duplicate, scale, "
                      "offset)"),
            std::string::npos);
  EXPECT_NE(ErrorOf("cheese,holes=0").find("bad value '0' for holes (expected an integer 1..1000)"),
            std::string::npos);
  EXPECT_NE(ErrorOf("cheese,cells=2000,holes=8").find("holes=8 do not fit at cells=2000"),
            std::string::npos);
  EXPECT_NE(ErrorOf("islands,cells=2000,islands=64").find("needs cells >= 9600"),
            std::string::npos);
  EXPECT_NE(ErrorOf("rings,rings=1").find("bad value '1' for rings"), std::string::npos);
  EXPECT_NE(ErrorOf("graded,ratio=0.5").find("bad value '0.5' for ratio"), std::string::npos);
  EXPECT_NE(ErrorOf("graded,ratio=nan").find("bad value"), std::string::npos);
  EXPECT_NE(ErrorOf("cycle,cells=0").find("out of range"), std::string::npos);
}

}  // namespace
}  // namespace xmpvo
