// SPDX-License-Identifier: Apache-2.0
// Shared helpers of the visibility-sorter tests: meshes loaded once per test process, the
// reference behind relation (MPVO's face arcs plus brute-force boundary arcs), order
// checks (permutation, linear extension), viewpoint generators and exact point location.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "engine/audit/order_audit.h"
#include "engine/geometry/camera.h"
#include "engine/geometry/predicates.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/tet_mesh.h"
#include "engine/mesh/topology.h"
#include "engine/sort/boundary_arcs.h"
#include "engine/sort/face_sides.h"
#include "engine/sort/sort_types.h"
#include "engine/sort/visibility_sorter.h"
#include "test_paths.h"

namespace xmpvo::test {

using Arc = std::pair<uint32_t, uint32_t>;  // first must come before second

// A mesh with its topology and (on first need) its audit, loaded once per process: the
// sorter tests look at the same few meshes from many views.
struct LoadedMesh {
  std::string spec;
  TetMesh mesh;
  Topology topo;
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};

  Vec3 Centre() const { return Scale(Add(lo, hi), 0.5); }
  double Diagonal() const { return Length(Sub(hi, lo)); }

  // nullptr (after a gtest failure) when Embree refuses the mesh.
  const OrderAudit* Audit() const {
    if (!audit_) {
      Result<OrderAudit> a = OrderAudit::Create(mesh);
      if (!a.ok()) {
        ADD_FAILURE() << spec << ": OrderAudit::Create: " << a.message();
        return nullptr;
      }
      audit_ = std::make_unique<OrderAudit>(std::move(a.value()));
    }
    return audit_.get();
  }

 private:
  mutable std::unique_ptr<OrderAudit> audit_;
};

// nullptr (after a gtest failure naming the problem) when the mesh does not load.
inline const LoadedMesh* GetMesh(const std::string& spec, bool reorder = true) {
  static std::map<std::pair<std::string, bool>, std::unique_ptr<LoadedMesh>> cache;
  auto it = cache.find({spec, reorder});
  if (it != cache.end()) return it->second.get();
  LoadOptions options;
  options.reorder = reorder;
  Result<TetMesh> mesh = LoadMesh(spec, options);
  if (!mesh.ok()) {
    ADD_FAILURE() << spec << ": " << mesh.message();
    return nullptr;
  }
  auto loaded = std::make_unique<LoadedMesh>();
  loaded->spec = spec;
  loaded->mesh = std::move(mesh.value());
  Result<Topology> topo = BuildTopology(loaded->mesh);
  if (!topo.ok()) {
    ADD_FAILURE() << spec << ": " << topo.message();
    return nullptr;
  }
  loaded->topo = std::move(topo.value());
  const double inf = std::numeric_limits<double>::infinity();
  loaded->lo = {inf, inf, inf};
  loaded->hi = {-inf, -inf, -inf};
  for (uint32_t v = 0; v < loaded->mesh.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k) {
      loaded->lo[k] = std::min(loaded->lo[k], loaded->mesh.position(v)[k]);
      loaded->hi[k] = std::max(loaded->hi[k], loaded->mesh.position(v)[k]);
    }
  const LoadedMesh* result = loaded.get();
  cache[{spec, reorder}] = std::move(loaded);
  return result;
}

// MPVO's arcs from ClassifyFaces' masks: bit k = neighbour k before the tet, bit 4+k = after.
inline std::vector<Arc> MaskArcs(const Topology& topo, const std::vector<uint8_t>& masks) {
  std::vector<Arc> arcs;
  for (uint32_t t = 0; t < masks.size(); ++t)
    for (int k = 0; k < 4; ++k) {
      const uint32_t n = topo.neighbor(t, k);
      if (masks[t] & (1u << k)) arcs.push_back({n, t});
      if (masks[t] & (1u << (4 + k))) arcs.push_back({t, n});
    }
  return arcs;
}

// The reference behind relation for `view`: MPVO's face arcs and the boundary arcs of the
// brute-force pair search (every back-facing against every front-facing non-hull facet).
struct Reference {
  std::vector<Arc> arcs;       // face arcs (each listed from both sides) and boundary arcs
  uint64_t mpvo_arcs = 0;      // ClassifyFaces' count: interior faces given an order
  uint64_t boundary_arcs = 0;  // arcs the brute-force search added (before dedup)
  SortStats boundary_stats;
};

inline Reference ReferenceRelation(const LoadedMesh& m, const View& view) {
  Reference ref;
  std::vector<uint8_t> masks;
  uint64_t fallbacks = 0;
  ref.mpvo_arcs = ClassifyFaces(m.mesh, m.topo, view.eye, masks, fallbacks);
  ref.arcs = MaskArcs(m.topo, masks);
  BoundaryArcFinder finder(m.mesh, m.topo);
  const size_t face_arcs = ref.arcs.size();
  std::vector<int8_t> facing;
  finder.Facing(view.eye, facing);
  finder.Find(view, facing, PairSearch::kBrute, 0, ref.arcs, ref.boundary_stats);
  ref.boundary_arcs = ref.arcs.size() - face_arcs;
  return ref;
}

inline std::string EyeText(const Vec3& eye) {
  std::ostringstream s;
  s.precision(17);
  s << "(" << eye[0] << ", " << eye[1] << ", " << eye[2] << ")";
  return s.str();
}

// Every tet exactly once.
inline testing::AssertionResult IsCompleteOrder(const std::vector<uint32_t>& order,
                                                uint32_t num_tets) {
  if (order.size() != num_tets)
    return testing::AssertionFailure()
           << "order has " << order.size() << " entries for " << num_tets << " tets";
  std::vector<uint8_t> seen(num_tets, 0);
  for (size_t i = 0; i < order.size(); ++i) {
    if (order[i] >= num_tets)
      return testing::AssertionFailure() << "order[" << i << "] = " << order[i] << " out of range";
    if (seen[order[i]]++)
      return testing::AssertionFailure()
             << "tet " << order[i] << " listed twice (again at " << i << ")";
  }
  return testing::AssertionSuccess();
}

// rank[tet] = position in `order` (kNoCell when absent).
inline std::vector<uint32_t> Ranks(const std::vector<uint32_t>& order, uint32_t num_tets) {
  std::vector<uint32_t> rank(num_tets, kNoCell);
  for (uint32_t i = 0; i < order.size(); ++i)
    if (order[i] < num_tets) rank[order[i]] = i;
  return rank;
}

// rank[first] < rank[second] for every arc; the failure names the count and the first arcs.
inline testing::AssertionResult IsLinearExtension(const std::vector<uint32_t>& order,
                                                  const std::vector<Arc>& arcs, uint32_t num_tets) {
  const std::vector<uint32_t> rank = Ranks(order, num_tets);
  uint64_t bad = 0;
  std::ostringstream examples;
  for (const Arc& a : arcs)
    if (rank[a.first] == kNoCell || rank[a.second] == kNoCell || rank[a.first] >= rank[a.second]) {
      if (bad < 3)
        examples << " [tet " << a.first << " (rank " << rank[a.first] << ") must precede tet "
                 << a.second << " (rank " << rank[a.second] << ")]";
      ++bad;
    }
  if (bad == 0) return testing::AssertionSuccess();
  return testing::AssertionFailure()
         << bad << " of " << arcs.size() << " arcs violated:" << examples.str();
}

// Deterministic, library-independent random numbers (splitmix64).
class TestRng {
 public:
  explicit TestRng(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double Uniform() { return double(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  uint64_t Below(uint64_t n) { return Next() % n; }
  Vec3 UnitVector() {
    for (;;) {
      const Vec3 v{Uniform(-1, 1), Uniform(-1, 1), Uniform(-1, 1)};
      const double l = Length(v);
      if (l > 0.1 && l <= 1) return Scale(v, 1 / l);
    }
  }

 private:
  uint64_t state_;
};

inline Vec3 TetCentroid(const TetMesh& mesh, uint32_t t) {
  Vec3 c{0, 0, 0};
  for (int q = 0; q < 4; ++q)
    for (int k = 0; k < 3; ++k) c[k] += 0.25 * mesh.position(mesh.tet(t)[q])[k];
  return c;
}

// Whether the closed tet t contains p, exactly: no face has p strictly on its outer side.
inline bool TetContains(const TetMesh& mesh, uint32_t t, const Vec3& p) {
  for (int k = 0; k < 4; ++k) {
    const auto v = FacetVertices(mesh, 4 * t + k);
    if (Orient3d(mesh.position(v[0]), mesh.position(v[1]), mesh.position(v[2]), p.data()) > 0)
      return false;
  }
  return true;
}

inline bool InAnyTet(const TetMesh& mesh, const Vec3& p) {
  for (uint32_t t = 0; t < mesh.num_tets(); ++t)
    if (TetContains(mesh, t, p)) return true;
  return false;
}

inline Vec3 FacetCentroid(const TetMesh& mesh, uint32_t facet) {
  const auto v = FacetVertices(mesh, facet);
  Vec3 c{0, 0, 0};
  for (uint32_t w : v)
    for (int k = 0; k < 3; ++k) c[k] += mesh.position(w)[k] / 3;
  return c;
}

// Outward unit normal of facet 4*t+k (out of tet t).
inline Vec3 FacetNormal(const TetMesh& mesh, uint32_t facet) {
  const auto v = FacetVertices(mesh, facet);
  Vec3 p[3];
  for (int i = 0; i < 3; ++i)
    p[i] = {mesh.position(v[i])[0], mesh.position(v[i])[1], mesh.position(v[i])[2]};
  return Normalize(Cross(Sub(p[1], p[0]), Sub(p[2], p[0])));
}

// An eye in a void or gap: just off a non-hull boundary facet along its outward normal
// (out of the solid), checked exactly to lie in no tet. The facets are tried from a seeded
// start; nullopt when none qualifies.
inline std::optional<Vec3> EyeInVoid(const LoadedMesh& m, uint64_t seed) {
  std::vector<uint32_t> facets;
  for (uint32_t i = 0; i < m.topo.num_boundary_facets(); ++i)
    if (!m.topo.boundary_on_hull[i]) facets.push_back(m.topo.boundary_facets[i]);
  if (facets.empty()) return std::nullopt;
  TestRng rng(seed);
  const size_t start = rng.Below(facets.size());
  for (size_t i = 0; i < std::min<size_t>(facets.size(), 50); ++i) {
    const uint32_t f = facets[(start + i * 7919) % facets.size()];
    const auto v = FacetVertices(m.mesh, f);
    const double size = Length(
        Sub(Vec3{m.mesh.position(v[1])[0], m.mesh.position(v[1])[1], m.mesh.position(v[1])[2]},
            Vec3{m.mesh.position(v[0])[0], m.mesh.position(v[0])[1], m.mesh.position(v[0])[2]}));
    const Vec3 eye = Add(FacetCentroid(m.mesh, f), Scale(FacetNormal(m.mesh, f), 0.01 * size));
    if (!InAnyTet(m.mesh, eye)) return eye;
  }
  return std::nullopt;
}

// A camera at `eye` looking at the bounding-box centre with a field of view that holds
// the whole box (90 degrees when the eye is inside its bounding sphere).
inline Camera AimedCamera(const LoadedMesh& m, const Vec3& eye, uint32_t pixels) {
  Camera c;
  c.eye = eye;
  c.target = m.Centre();
  const Vec3 d = Sub(c.target, eye);
  const double dist = Length(d), radius = 0.5 * m.Diagonal();
  c.fov_deg =
      dist > radius * 1.05 ? std::min(120.0, 2.2 * std::asin(radius / dist) * 180 / M_PI) : 90;
  c.up = std::abs(d[2]) > 0.9 * dist ? Vec3{0, 1, 0} : Vec3{0, 0, 1};
  c.width = c.height = pixels;
  return c;
}

// The audit of `order` for `rays`; failures of the audit itself are gtest failures.
inline std::optional<AuditResult> RunAudit(const LoadedMesh& m, const std::vector<uint32_t>& order,
                                           const AuditRays& rays) {
  const OrderAudit* audit = m.Audit();
  if (!audit) return std::nullopt;
  Result<AuditResult> r = audit->Run(order, rays);
  if (!r.ok()) {
    ADD_FAILURE() << m.spec << ": audit: " << r.message();
    return std::nullopt;
  }
  return std::move(r.value());
}

// Rays for an order made without a camera: from outside the bounding box a camera aimed
// at the mesh (every ray of it is a ray from the eye, and most of them hit), otherwise
// `sphere` directions around the eye.
inline AuditRays RaysFor(const LoadedMesh& m, const Vec3& eye, uint64_t sphere,
                         uint32_t pixels = 128) {
  bool outside = false;
  for (int k = 0; k < 3; ++k) outside = outside || eye[k] < m.lo[k] || eye[k] > m.hi[k];
  return outside ? AuditRays::ForCamera(AimedCamera(m, eye, pixels))
                 : AuditRays::Sphere(eye, sphere);
}

inline std::string AuditText(const AuditResult& a) {
  std::ostringstream s;
  s << a.violating_rays << " violating of " << a.rays_hit << " hit rays (" << a.rays << " cast, "
    << a.ambiguous_rays << " ambiguous, " << a.missing_cells << " missing cells)";
  if (!a.examples.empty())
    s << "; first: ray " << a.examples[0].ray << ", tet " << a.examples[0].farther_tet << " (rank "
      << a.examples[0].farther_rank << ") behind tet " << a.examples[0].nearer_tet << " (rank "
      << a.examples[0].nearer_rank << ")";
  return s.str();
}

inline SortParams Params(SortMethod method, uint32_t grid = 20, bool adaptive = false,
                         uint32_t box_limit = SortParams{}.box_limit) {
  SortParams p;
  p.method = method;
  p.grid = grid;
  p.adaptive = adaptive;
  p.box_limit = box_limit;
  return p;
}

inline std::string ParamsText(const SortParams& p) {
  std::string s = SortMethodName(p.method);
  if (p.method == SortMethod::kXmpvo)
    s += p.adaptive
             ? " adaptive"
             : " grid " + std::to_string(p.grid) + " box limit " + std::to_string(p.box_limit);
  return s;
}

}  // namespace xmpvo::test
