// SPDX-License-Identifier: Apache-2.0
// The audit's two modes, ray by ray: the walk (boundary faces from Embree, the mesh walked
// in between) must give every ray the verdict of the all-hits cross-check, on meshes with
// cavities, voids, cracks, slivers, cycles and far or degenerate eyes; and the sampled rays
// of a stride are the stride-1 rays at those pixels.
#include <algorithm>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "engine/audit/order_audit.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/raw_mesh.h"
#include "engine/mesh/topology.h"
#include "engine/sort/visibility_sorter.h"
#include "jobs/bench/bench_method.h"
#include "jobs/bench/stability_suite.h"
#include "crack_mesh.h"
#include "test_paths.h"

namespace xmpvo {
namespace {

TetMesh Load(const std::string& spec) {
  Result<TetMesh> mesh = LoadMesh(spec);
  EXPECT_TRUE(mesh.ok()) << mesh.message();
  return std::move(mesh).value();
}

std::vector<uint32_t> RandomOrder(uint32_t n, uint32_t seed) {
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin(), order.end(), std::mt19937(seed));
  return order;
}

std::vector<uint32_t> SortedOrder(const TetMesh& mesh, SortMethod method, const Vec3& eye) {
  Result<Topology> topo = BuildTopology(mesh);
  EXPECT_TRUE(topo.ok()) << topo.message();
  SortParams params;
  params.method = method;
  std::unique_ptr<VisibilitySorter> sorter = MakeSorter(mesh, topo.value(), params);
  View view;
  view.eye = eye;
  return sorter->Sort(view).order;
}

BoundingBox Bounds(const TetMesh& m) { return VertexBounds(m); }

AuditRays LookAt(const TetMesh& mesh, const Vec3& eye, uint32_t w, uint32_t h, double fov = 0) {
  const BoundingBox b = Bounds(mesh);
  Camera c;
  c.eye = eye;
  c.target = Scale(Add(b.lo, b.hi), 0.5);
  const double radius = 0.5 * Length(Sub(b.hi, b.lo)), dist = Length(Sub(c.target, eye));
  c.fov_deg =
      fov > 0 ? fov : (dist > 1.05 * radius ? 2.2 * std::asin(radius / dist) * 180 / M_PI : 90.0);
  c.width = w;
  c.height = h;
  return AuditRays::ForCamera(c);
}

// Runs both modes with per-ray outcomes; every count, example and ray must agree.
AuditResult ExpectSameVerdicts(const OrderAudit& audit, const std::vector<uint32_t>& order,
                               AuditRays rays, const std::string& what) {
  rays.keep_per_ray = true;
  rays.mode = AuditMode::kWalk;
  Result<AuditResult> walk = audit.Run(order, rays);
  rays.mode = AuditMode::kAllHits;
  Result<AuditResult> all = audit.Run(order, rays);
  EXPECT_TRUE(walk.ok() && all.ok()) << what;
  if (!walk.ok() || !all.ok()) return {};
  const AuditResult &a = walk.value(), &b = all.value();
  EXPECT_EQ(a.mode, AuditMode::kWalk);
  EXPECT_EQ(b.mode, AuditMode::kAllHits);
  EXPECT_EQ(a.rays, b.rays) << what;
  EXPECT_EQ(a.rays_hit, b.rays_hit) << what;
  EXPECT_EQ(a.violating_rays, b.violating_rays) << what;
  EXPECT_EQ(a.violating_pairs, b.violating_pairs) << what;
  EXPECT_EQ(a.ambiguous_rays, b.ambiguous_rays) << what;
  EXPECT_EQ(a.missing_cells, b.missing_cells) << what;
  EXPECT_EQ(a.missing_examples, b.missing_examples) << what;
  EXPECT_EQ(a.eye_cells, b.eye_cells) << what;
  EXPECT_EQ(b.fallback_rays, 0u) << what;
  EXPECT_LE(a.fallback_rays, a.rays) << what;
  EXPECT_EQ(a.examples.size(), b.examples.size()) << what;
  for (size_t i = 0; i < std::min(a.examples.size(), b.examples.size()); ++i) {
    EXPECT_EQ(a.examples[i].ray, b.examples[i].ray) << what;
    EXPECT_EQ(a.examples[i].farther_cell, b.examples[i].farther_cell) << what;
    EXPECT_EQ(a.examples[i].nearer_cell, b.examples[i].nearer_cell) << what;
    EXPECT_EQ(a.examples[i].farther_rank, b.examples[i].farther_rank) << what;
  }
  EXPECT_EQ(a.per_ray.size(), b.per_ray.size()) << what;
  uint64_t differing = 0;
  for (size_t i = 0; i < std::min(a.per_ray.size(), b.per_ray.size()); ++i) {
    const RayOutcome &x = a.per_ray[i], &y = b.per_ray[i];
    if (x.verdict != y.verdict || x.cells != y.cells || x.violating_pairs != y.violating_pairs) {
      if (++differing <= 5)
        ADD_FAILURE() << what << ": ray " << i << ": walk verdict " << int(x.verdict) << " cells "
                      << x.cells << " pairs " << x.violating_pairs << ", all hits verdict "
                      << int(y.verdict) << " cells " << y.cells << " pairs " << y.violating_pairs;
    }
  }
  EXPECT_EQ(differing, 0u) << what;
  return a;
}

// Eyes around and inside a mesh: a ring outside, the far eye, the centre.
std::vector<Vec3> Eyes(const TetMesh& mesh, int n) {
  const BoundingBox b = Bounds(mesh);
  const Vec3 c = Scale(Add(b.lo, b.hi), 0.5);
  const double r = Length(Sub(b.hi, b.lo));
  std::vector<Vec3> eyes;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * (i + 0.37) / n;
    eyes.push_back(Add(c, {r * std::cos(a), r * std::sin(a), 0.3 * r * std::sin(3 * a + 1)}));
  }
  return eyes;
}

TEST(AuditModes, SameVerdictsOnBoxAndCheeseFromOutside) {
  for (const char* spec : {"builtin:box,cells=3000", "builtin:cheese,cells=8000"}) {
    const TetMesh mesh = Load(spec);
    Result<OrderAudit> audit = OrderAudit::Create(mesh);
    ASSERT_TRUE(audit.ok()) << audit.message();
    int view = 0;
    for (const Vec3& eye : Eyes(mesh, 4)) {
      const std::string what = std::string(spec) + " view " + std::to_string(view++);
      const AuditRays rays = LookAt(mesh, eye, 61, 47);  // partial 4 x 4 tiles
      const AuditResult random = ExpectSameVerdicts(audit.value(), RandomOrder(mesh.num_tets(), 3),
                                                    rays, what + " random");
      EXPECT_GT(random.violating_rays, 0u);
      // Right orders: exact (no violations), and the centroid order (a few).
      const AuditResult exact = ExpectSameVerdicts(
          audit.value(), SortedOrder(mesh, SortMethod::kXmpvo, eye), rays, what + " xmpvo");
      EXPECT_EQ(exact.violating_rays, 0u);
      ExpectSameVerdicts(audit.value(), SortedOrder(mesh, SortMethod::kCentroid, eye), rays,
                         what + " centroid");
      // Some cells missing from the order.
      std::vector<uint32_t> partial = RandomOrder(mesh.num_tets(), 4);
      partial.resize(partial.size() * 2 / 3);
      const AuditResult p = ExpectSameVerdicts(audit.value(), partial, rays, what + " partial");
      EXPECT_GT(p.missing_cells, 0u);
      // The walk decides most rays itself.
      EXPECT_LT(random.fallback_rays, random.rays / 10) << what;
    }
  }
}

// The walk keeps per-cell data of one mesh and eye in a per-thread cache: Runs of two meshes
// (the same cell indices, other cells) and of two eyes interleaved on one thread must each
// see their own, and one thread must give what two give, ray by ray.
TEST(AuditModes, SameVerdictsWhenRunsOfMeshesAndEyesInterleaveAndForAnyThreadCount) {
  const TetMesh cheese = Load("builtin:cheese,cells=8000"), box = Load("builtin:box,cells=8000");
  Result<OrderAudit> ca = OrderAudit::Create(cheese), ba = OrderAudit::Create(box);
  ASSERT_TRUE(ca.ok() && ba.ok());
  const std::vector<Vec3> eyes = Eyes(cheese, 2);
  const std::vector<uint32_t> corder = SortedOrder(cheese, SortMethod::kCentroid, eyes[0]);
  const std::vector<uint32_t> border = RandomOrder(box.num_tets(), 5);
  AuditRays c0 = LookAt(cheese, eyes[0], 64, 48), c1 = LookAt(cheese, eyes[1], 64, 48),
            b0 = LookAt(box, Eyes(box, 2)[0], 64, 48);
  c0.keep_per_ray = c1.keep_per_ray = b0.keep_per_ray = true;
  auto same = [](const AuditResult& x, const AuditResult& y, const std::string& what) {
    EXPECT_EQ(x.violating_rays, y.violating_rays) << what;
    EXPECT_EQ(x.ambiguous_rays, y.ambiguous_rays) << what;
    EXPECT_EQ(x.walked_cells, y.walked_cells) << what;
    ASSERT_EQ(x.per_ray.size(), y.per_ray.size()) << what;
    for (size_t i = 0; i < x.per_ray.size(); ++i) {
      EXPECT_EQ(int(x.per_ray[i].verdict), int(y.per_ray[i].verdict)) << what << " ray " << i;
      EXPECT_EQ(x.per_ray[i].cells, y.per_ray[i].cells) << what << " ray " << i;
      EXPECT_EQ(x.per_ray[i].violating_pairs, y.per_ray[i].violating_pairs) << what << " ray " << i;
    }
  };
  const AuditResult ref_c0 = ExpectSameVerdicts(ca.value(), corder, c0, "cheese eye 0");
  const AuditResult ref_c1 = ExpectSameVerdicts(ca.value(), corder, c1, "cheese eye 1");
  const AuditResult ref_b0 = ExpectSameVerdicts(ba.value(), border, b0, "box");
  EXPECT_GT(ref_c0.violating_rays + ref_b0.violating_rays, 0u);
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  for (int round = 0; round < 2; ++round) {
    Result<AuditResult> x = ca->Run(corder, c0), y = ba->Run(border, b0), z = ca->Run(corder, c1);
    ASSERT_TRUE(x.ok() && y.ok() && z.ok());
    same(x.value(), ref_c0, "cheese eye 0, one thread, round " + std::to_string(round));
    same(y.value(), ref_b0, "box, one thread, round " + std::to_string(round));
    same(z.value(), ref_c1, "cheese eye 1, one thread, round " + std::to_string(round));
  }
}

TEST(AuditModes, SameVerdictsForEyesInsideOnFacesEdgesVerticesAndInCavities) {
  const TetMesh box = Load("builtin:box,cells=1000");  // an integer grid
  Result<OrderAudit> audit = OrderAudit::Create(box);
  ASSERT_TRUE(audit.ok());
  const std::vector<uint32_t> order = RandomOrder(box.num_tets(), 5);
  for (const Vec3& eye : {Vec3{2.31, 1.62, 3.77},  // inside a cell
                          Vec3{2.31, 1.62, 4.0},   // on a face
                          Vec3{2, 1, 4.5},         // on an edge
                          Vec3{2, 2, 5},           // on an interior vertex
                          Vec3{0, 1.37, 4.61},     // on the hull
                          Vec3{0, 0, 0}}) {        // on a hull corner
    const std::string what = "box eye (" + std::to_string(eye[0]) + ", " + std::to_string(eye[1]) +
                             ", " + std::to_string(eye[2]) + ")";
    ExpectSameVerdicts(audit.value(), order, AuditRays::Sphere(eye, 3000), what + " sphere");
    AuditRays cam = LookAt(box, eye, 40, 30, 100);
    cam.camera->target = Add(eye, {0.31, 0.77, -0.19});
    ExpectSameVerdicts(audit.value(), order, cam, what + " camera");
  }

  const TetMesh cheese = Load("builtin:cheese,cells=8000");
  Result<OrderAudit> ca = OrderAudit::Create(cheese);
  ASSERT_TRUE(ca.ok());
  // The default job's keyframes: from outside into a cavity, across the solid, out.
  const Vec3 key[][2] = {{{80, 70, 34}, {17, 17, 16}},     {{48, 44, 14}, {26, 26, 8.5}},
                         {{28.5, 28, 8.8}, {20, 20, 8}},   {{25, 24.5, 8.5}, {20, 20, 20}},
                         {{24.3, 24.2, 23}, {15, 15, 30}}, {{5, 8, 60}, {17, 17, 16}}};
  for (const auto& k : key) {
    Camera c;
    c.eye = k[0];
    c.target = k[1];
    c.fov_deg = 50;
    c.width = 64;
    c.height = 36;
    const std::string what = "cheese keyframe eye (" + std::to_string(k[0][0]) + ", ...)";
    ExpectSameVerdicts(ca.value(), RandomOrder(cheese.num_tets(), 6), AuditRays::ForCamera(c),
                       what + " random");
    ExpectSameVerdicts(ca.value(), SortedOrder(cheese, SortMethod::kCentroid, c.eye),
                       AuditRays::ForCamera(c), what + " centroid");
    ExpectSameVerdicts(ca.value(), RandomOrder(cheese.num_tets(), 7),
                       AuditRays::Sphere(c.eye, 2000), what + " sphere");
  }
}

// Pixel rays exactly along grid lines and through grid vertices: ambiguous rays, which the
// walk hands to the all-hits path.
TEST(AuditModes, SameVerdictsForRaysThroughEdgesAndVertices) {
  const TetMesh box = Load("builtin:box,cells=1000");
  Result<OrderAudit> audit = OrderAudit::Create(box);
  ASSERT_TRUE(audit.ok());
  const BoundingBox b = Bounds(box);
  Camera c;
  c.eye = {-5, 2, 3};  // on a grid line's extension: the centre pixel runs along it
  c.target = {b.hi[0], 2, 3};
  c.up = {0, 0, 1};
  c.fov_deg = 60;
  c.width = c.height = 41;
  const AuditResult r = ExpectSameVerdicts(audit.value(), RandomOrder(box.num_tets(), 8),
                                           AuditRays::ForCamera(c), "grid-aligned camera");
  EXPECT_GT(r.ambiguous_rays, 0u);
  EXPECT_GT(r.fallback_rays, 0u);
}

TEST(AuditModes, SameVerdictsOnAFarEyeSliversRingsCyclesAndIntersectingCells) {
  struct Case {
    const char* spec;
    double far;  // eye distance in diagonals
  };
  for (const Case& k :
       {Case{"builtin:box,cells=1000", 1000}, Case{"builtin:slivers", 1.5},
        Case{"builtin:rings", 1.5}, Case{"builtin:cycle", 1.5}, Case{"builtin:intersecting", 1.5},
        Case{"builtin:cheese,cells=3000", 300}}) {
    const TetMesh mesh = Load(k.spec);
    Result<OrderAudit> audit = OrderAudit::Create(mesh);
    ASSERT_TRUE(audit.ok()) << k.spec << ": " << audit.message();
    const BoundingBox b = Bounds(mesh);
    const Vec3 c = Scale(Add(b.lo, b.hi), 0.5);
    const double diag = Length(Sub(b.hi, b.lo));
    const Vec3 eye = Add(c, Scale(Normalize(Vec3{0.8, -0.55, 0.45}), k.far * diag));
    const AuditRays rays = LookAt(mesh, eye, 48, 36);
    ExpectSameVerdicts(audit.value(), RandomOrder(mesh.num_tets(), 9), rays,
                       std::string(k.spec) + " random");
    ExpectSameVerdicts(audit.value(), SortedOrder(mesh, SortMethod::kXmpvo, eye), rays,
                       std::string(k.spec) + " xmpvo");
    ExpectSameVerdicts(audit.value(), RandomOrder(mesh.num_tets(), 10), AuditRays::Sphere(c, 2000),
                       std::string(k.spec) + " sphere at the centre");
  }
}

TEST(AuditModes, SameVerdictsAcrossANonconformingCrack) {
  const TetMesh mesh = test::CrackMesh();
  Result<OrderAudit> audit = OrderAudit::Create(mesh);
  ASSERT_TRUE(audit.ok());
  for (const Vec3& eye : {Vec3{0.35, 2.5, 0.45}, Vec3{0.65, -2.5, 0.3}}) {
    const AuditResult r = ExpectSameVerdicts(audit.value(), RandomOrder(mesh.num_tets(), 13),
                                             LookAt(mesh, eye, 40, 40), "crack");
    EXPECT_GT(r.violating_rays, 100u);
  }
}

TEST(AuditModes, SameVerdictsOnRealMeshesWithVoids) {
  for (const char* name : {"spx.inp", "t5_voids_50k.msh"}) {
    const std::string path = test::SharedMesh(name);
    Result<TetMesh> loaded = LoadMesh(path);
    if (!loaded.ok()) GTEST_SKIP() << path << ": " << loaded.message();
    const TetMesh& mesh = loaded.value();
    Result<OrderAudit> audit = OrderAudit::Create(mesh);
    ASSERT_TRUE(audit.ok()) << audit.message();
    const BoundingBox b = Bounds(mesh);
    const Vec3 c = Scale(Add(b.lo, b.hi), 0.5);
    for (const Vec3& eye : Eyes(mesh, 2)) {
      const AuditRays rays = LookAt(mesh, eye, 48, 32);
      ExpectSameVerdicts(audit.value(), RandomOrder(mesh.num_tets(), 14), rays,
                         std::string(name) + " random");
      ExpectSameVerdicts(audit.value(), SortedOrder(mesh, SortMethod::kCentroid, eye), rays,
                         std::string(name) + " centroid");
    }
    ExpectSameVerdicts(audit.value(), RandomOrder(mesh.num_tets(), 15), AuditRays::Sphere(c, 1500),
                       std::string(name) + " sphere at the centre");
  }
}

// Every case of the stability suite (degenerate, scaled, cracked, cyclic meshes and eyes on
// facet planes) audited both ways: the same outcome per case and method.
TEST(AuditModes, SameOutcomesOnTheStabilitySuite) {
  StabilityOptions o;
  o.methods.clear();
  for (const char* name : {"centroid", "xmpvo"}) {
    Result<BenchMethod> m = ParseBenchMethod(name);
    ASSERT_TRUE(m.ok());
    o.methods.push_back(m.value());
  }
  o.width = 48;
  o.height = 36;
  o.sphere_rays = 4000;
  o.shared_meshes = std::string(XMPVO_SOURCE_DIR) + "/../shared/meshes";
  o.audit_mode = AuditMode::kWalk;
  Result<StabilityReport> walk = RunStabilitySuite(o);
  o.audit_mode = AuditMode::kAllHits;
  Result<StabilityReport> all = RunStabilitySuite(o);
  ASSERT_TRUE(walk.ok() && all.ok());
  ASSERT_EQ(walk->cases.size(), all->cases.size());
  for (size_t i = 0; i < walk->cases.size(); ++i) {
    const StabilityCaseResult &a = walk->cases[i], &b = all->cases[i];
    EXPECT_EQ(a.error, b.error);
    ASSERT_EQ(a.outcomes.size(), b.outcomes.size());
    for (size_t j = 0; j < a.outcomes.size(); ++j) {
      const std::string what = a.info.name + " " + a.outcomes[j].method;
      EXPECT_EQ(a.outcomes[j].rays, b.outcomes[j].rays) << what;
      EXPECT_EQ(a.outcomes[j].rays_hit, b.outcomes[j].rays_hit) << what;
      EXPECT_EQ(a.outcomes[j].violating_rays, b.outcomes[j].violating_rays) << what;
      EXPECT_EQ(a.outcomes[j].ambiguous_rays, b.outcomes[j].ambiguous_rays) << what;
      EXPECT_EQ(a.outcomes[j].verdict, b.outcomes[j].verdict) << what;
    }
  }
}

// The walk steps a camera tile's rays as a packet (the rays in one cell decided in SIMD
// lanes together): lanes that part at an edge or a vertex, that leave the mesh or a cavity
// while others go on, that start in one cell or in a void, and partial tiles at the image
// border must each keep the all-hits verdict, and most cells must be decided in the lanes
// (rays alone in their cell take the scalar step).
TEST(AuditPacket, SameVerdictsWhenPacketsSplitAtEdgesVerticesVoidsAndTheBoundary) {
  const TetMesh box = Load("builtin:box,cells=1000");  // an integer grid
  Result<OrderAudit> ba = OrderAudit::Create(box);
  ASSERT_TRUE(ba.ok());
  const std::vector<uint32_t> border = RandomOrder(box.num_tets(), 21);
  struct View {
    Vec3 eye, target;
    double fov;
    uint32_t w, h;
    const char* what;
    bool walked = true;  // false: every ray starts at an edge function of 0 (all hits decide)
  };
  const BoundingBox b = Bounds(box);
  const View views[] = {
      // Rays of one tile on both sides of grid planes x = 2, y = 2 (through their line of
      // intersection at the centre pixel): lanes part at faces, edges and a vertex row.
      {{2, 2, -3}, {2, 2, b.hi[2]}, 40, 16, 16, "along the grid line x = y = 2"},
      // Every pixel centre of row 6 and column 6 in a grid plane: tiles split at an edge.
      {{-4, 2.0, 2.0}, {b.hi[0], 2.0, 2.0}, 53, 13, 13, "grid planes through tile rows"},
      // The mesh's silhouette crosses tiles: some lanes miss, others walk.
      {{-6, -5, 9}, Scale(Add(b.lo, b.hi), 0.5), 25, 37, 29, "silhouette across tiles"},
      // Inside a cell: every lane starts in the same cell and leaves by the hull.
      {{2.31, 1.62, 3.77}, {4.9, 3.3, 1.2}, 90, 31, 22, "eye inside a cell"},
      // On an interior face: lanes start in the cells on either side.
      {{2.31, 1.62, 4.0}, {3.1, 2.7, 6.6}, 100, 24, 20, "eye on an interior face"},
      // On an interior vertex: every ray starts on edges through the eye, so each is
      // re-decided with all hits, packet or not.
      {{2, 2, 2}, {4.1, 3.7, 4.6}, 70, 24, 20, "eye on an interior vertex", false},
  };
  for (const View& v : views) {
    Camera c;
    c.eye = v.eye;
    c.target = v.target;
    c.up = {0, 1, 0.01};
    c.fov_deg = v.fov;
    c.width = v.w;
    c.height = v.h;
    const AuditResult r = ExpectSameVerdicts(ba.value(), border, AuditRays::ForCamera(c), v.what);
    EXPECT_LE(r.packet_cells, r.walked_cells) << v.what;
    if (!v.walked) continue;
    EXPECT_GT(r.walked_cells, 0u) << v.what;
    EXPECT_GT(r.packet_cells, r.walked_cells / 2) << v.what;
  }

  // Cavities: from inside one (rays enter the solid from a void, lane by lane through other
  // boundary faces) and from outside through the cavities (lanes leave and re-enter).
  const TetMesh cheese = Load("builtin:cheese,cells=8000");
  Result<OrderAudit> ca = OrderAudit::Create(cheese);
  ASSERT_TRUE(ca.ok());
  // The default job's keyframes (a mesh of 34 x 34 x 32), scaled to this one's box.
  const double k = Bounds(cheese).hi[0] / 34;
  for (const auto& [eye, target] : {std::pair<Vec3, Vec3>{{25, 24.5, 8.5}, {20, 20, 20}},
                                    std::pair<Vec3, Vec3>{{24.3, 24.2, 23}, {15, 15, 30}},
                                    std::pair<Vec3, Vec3>{{48, 44, 14}, {26, 26, 8.5}}}) {
    Camera c;
    c.eye = Scale(eye, k);
    c.target = Scale(target, k);
    c.fov_deg = 50;
    c.width = 45;
    c.height = 26;
    const std::string what = "cheese from (" + std::to_string(eye[0]) + ", ...)";
    for (uint32_t stride : {1u, 3u}) {
      AuditRays rays = AuditRays::ForCamera(c);
      rays.stride = stride;
      const AuditResult r =
          ExpectSameVerdicts(ca.value(), SortedOrder(cheese, SortMethod::kCentroid, c.eye), rays,
                             what + " stride " + std::to_string(stride));
      EXPECT_GT(r.walked_cells, 0u) << what;
      // Rays 3 pixels apart part more often; a ray alone in its cell takes the scalar step.
      if (stride == 1) {
        EXPECT_GT(r.packet_cells, r.walked_cells / 2) << what;
      }
    }
  }
  // Sphere rays are not coherent: walked one by one.
  Result<AuditResult> sphere = ba->Run(border, AuditRays::Sphere({2.31, 1.62, 3.77}, 500));
  ASSERT_TRUE(sphere.ok());
  EXPECT_GT(sphere->walked_cells, 0u);
  EXPECT_EQ(sphere->packet_cells, 0u);
}

// A stride samples the stride-1 rays: same indices, same outcomes, ceil(w/s) x ceil(h/s).
TEST(AuditStride, SamplesTheStrideOneRays) {
  const TetMesh mesh = Load("builtin:cheese,cells=6000");
  Result<OrderAudit> audit = OrderAudit::Create(mesh);
  ASSERT_TRUE(audit.ok());
  const std::vector<uint32_t> order = RandomOrder(mesh.num_tets(), 16);
  AuditRays rays = LookAt(mesh, Eyes(mesh, 3)[1], 53, 38);
  rays.keep_per_ray = true;
  Result<AuditResult> full = audit->Run(order, rays);
  ASSERT_TRUE(full.ok());
  for (uint32_t s : {2u, 3u, 7u}) {
    rays.stride = s;
    Result<AuditResult> part = audit->Run(order, rays);
    ASSERT_TRUE(part.ok()) << part.message();
    EXPECT_EQ(part->stride, s);
    const uint64_t cols = (53 + s - 1) / s, rows = (38 + s - 1) / s;
    EXPECT_EQ(part->rays, cols * rows);
    uint64_t violating = 0, hit = 0;
    for (uint64_t j = 0; j < rows; ++j)
      for (uint64_t i = 0; i < cols; ++i) {
        const uint64_t x = std::min<uint64_t>(i * s + s / 2, 52),
                       y = std::min<uint64_t>(j * s + s / 2, 37);
        const RayOutcome &a = part->per_ray[y * 53 + x], &b = full->per_ray[y * 53 + x];
        EXPECT_EQ(a.verdict, b.verdict);
        EXPECT_EQ(a.cells, b.cells);
        violating += b.verdict == RayVerdict::kViolating;
        hit += b.verdict != RayVerdict::kMiss;
      }
    EXPECT_EQ(part->violating_rays, violating);
    EXPECT_EQ(part->rays_hit, hit);
    EXPECT_GT(violating, 0u);
  }
  rays.stride = 0;
  EXPECT_FALSE(audit->Run(order, rays).ok());
}

}  // namespace
}  // namespace xmpvo
