// SPDX-License-Identifier: Apache-2.0
// The exactness audit: caught swaps, agreement with an independent brute-force ray/tet
// intersection (no Embree), eyes inside a cell, on a face and in a cavity, determinism,
// re-use across eyes and threads, and the `xmpvo audit` command.
#include "engine/audit/order_audit.h"

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>
#include <thread>

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <nlohmann/json.hpp>

#include "engine/io/mesh_io.h"
#include "engine/mesh/raw_mesh.h"
#include "engine/mesh/topology.h"
#include "crack_mesh.h"
#include "test_paths.h"

namespace xmpvo {
namespace {

// --- Brute force: ray against the four face planes of every tet, no Embree. ---

struct BruteRay {
  bool ambiguous = false;
  std::vector<uint32_t> cells;                   // nearest first
  std::vector<std::pair<double, double>> spans;  // [entry, exit] per cell
};

BruteRay BruteCells(const TetMesh& m, const Vec3& eye, const Vec3& dir, double tol) {
  const Vec3 d = Normalize(dir);
  struct Seg {
    double in, out;
    uint32_t t;
  };
  std::vector<Seg> segs;
  BruteRay r;
  for (uint32_t t = 0; t < m.num_tets(); ++t) {
    double tin = -std::numeric_limits<double>::infinity(),
           tout = std::numeric_limits<double>::infinity();
    bool miss = false;
    for (int k = 0; k < 4 && !miss; ++k) {
      const auto& f = kTetFace[k];
      const double* pa = m.position(m.tet(t)[f[0]]);
      const double* pb = m.position(m.tet(t)[f[1]]);
      const double* pc = m.position(m.tet(t)[f[2]]);
      const Vec3 a{pa[0], pa[1], pa[2]}, b{pb[0], pb[1], pb[2]}, c{pc[0], pc[1], pc[2]};
      const Vec3 n = Cross(Sub(b, a), Sub(c, a));  // outward
      const double dn = Dot(n, d), num = Dot(n, Sub(a, eye));
      if (dn > 0)
        tout = std::min(tout, num / dn);
      else if (dn < 0)
        tin = std::max(tin, num / dn);
      else
        miss = num < 0;
    }
    if (miss) continue;
    const double lo = std::max(tin, 0.0);
    if (tout < lo - tol) continue;
    if (tout < tol) continue;  // behind the eye, or left at the eye (on its face, edge or vertex)
    if (tout - lo < tol) r.ambiguous = true;  // through an edge or vertex
    segs.push_back({lo, tout, t});
  }
  std::sort(segs.begin(), segs.end(), [](const Seg& a, const Seg& b) { return a.in < b.in; });
  for (size_t i = 0; i + 1 < segs.size(); ++i)
    if (segs[i + 1].in < segs[i].out - tol) r.ambiguous = true;  // overlap: not a clean chain
  for (const Seg& s : segs) {
    r.cells.push_back(s.t);
    r.spans.push_back({s.in, s.out});
  }
  return r;
}

uint32_t ViolatingPairs(const std::vector<uint32_t>& cells, const std::vector<uint32_t>& rank) {
  uint32_t n = 0;
  for (size_t i = 0; i + 1 < cells.size(); ++i) n += rank[cells[i + 1]] > rank[cells[i]];
  return n;
}

std::vector<uint32_t> Ranks(const std::vector<uint32_t>& order, uint32_t n) {
  std::vector<uint32_t> rank(n, kNoCell);
  for (size_t i = 0; i < order.size(); ++i) rank[order[i]] = static_cast<uint32_t>(i);
  return rank;
}

std::vector<uint32_t> RandomOrder(uint32_t n, uint32_t seed) {
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin(), order.end(), std::mt19937(seed));
  return order;
}

double Diagonal(const TetMesh& m) {
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (uint32_t v = 0; v < m.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k)
      lo[k] = std::min(lo[k], m.position(v)[k]), hi[k] = std::max(hi[k], m.position(v)[k]);
  return Length(Sub(hi, lo));
}

TetMesh Load(const std::string& spec) {
  Result<TetMesh> mesh = LoadMesh(spec);
  EXPECT_TRUE(mesh.ok()) << mesh.message();
  return std::move(mesh).value();
}

// Runs the audit with per-ray outcomes and compares every ray that neither method calls
// ambiguous with the brute force: same verdict, same number of cells, same wrong pairs.
AuditResult CompareWithBruteForce(const TetMesh& mesh, const std::vector<uint32_t>& order,
                                  AuditRays rays) {
  Result<OrderAudit> audit = OrderAudit::Create(mesh);
  EXPECT_TRUE(audit.ok()) << audit.message();
  rays.keep_per_ray = true;
  Result<AuditResult> r = audit->Run(order, rays);
  EXPECT_TRUE(r.ok()) << r.message();
  if (!r.ok()) return {};
  const std::vector<uint32_t> rank = Ranks(order, mesh.num_tets());
  const double tol = 1e-9 * Diagonal(mesh);
  CameraFrame frame;
  if (rays.camera) {
    EXPECT_TRUE(MakeCameraFrame(*rays.camera, frame));
  }
  const uint64_t nrays = r->rays;
  const Vec3 eye = rays.camera ? rays.camera->eye : rays.eye;
  uint64_t compared = 0, brute_violating = 0, skipped_violating = 0;
  for (uint64_t i = 0; i < nrays; ++i) {
    const RayOutcome& o = r->per_ray[i];
    const uint32_t w = rays.camera ? rays.camera->width : 0,
                   h = rays.camera ? rays.camera->height : 0;
    const Vec3 d = rays.camera ? frame.Direction(double(i % w) + 0.5, double(i / w) + 0.5, w, h)
                               : SphereRayDirection(i, nrays);
    const BruteRay b = BruteCells(mesh, eye, d, tol);
    const uint32_t pairs = ViolatingPairs(b.cells, rank);
    if (b.ambiguous || o.verdict == RayVerdict::kAmbiguous) {
      skipped_violating += pairs > 0;
      continue;
    }
    ++compared;
    brute_violating += pairs > 0;
    EXPECT_EQ(o.cells, b.cells.size()) << "ray " << i;
    EXPECT_EQ(o.violating_pairs, pairs) << "ray " << i;
    EXPECT_EQ(o.verdict, b.cells.empty() ? RayVerdict::kMiss
                                         : (pairs ? RayVerdict::kViolating : RayVerdict::kClean))
        << "ray " << i;
  }
  EXPECT_GE(compared, nrays * 99 / 100);  // ambiguous rays are a small fraction
  EXPECT_LE(r->ambiguous_rays, nrays / 100);
  // The totals agree up to the rays one side could not decide.
  EXPECT_GE(r->violating_rays + skipped_violating, brute_violating);
  EXPECT_LE(r->violating_rays, brute_violating + skipped_violating);
  return std::move(r).value();
}

// A row of identical tets along x, 3 apart: the eye far along +x sees them one behind
// the other, so the right order is by increasing x (farthest first).
TetMesh Row(int n) {
  RawMesh raw;
  raw.source = "row";
  for (int i = 0; i < n; ++i) {
    const double x = 3.0 * i;
    const uint32_t b = static_cast<uint32_t>(raw.positions.size() / 3);
    for (double p : {x, 0.0, 0.0, x + 1, 0.0, 0.0, x, 1.0, 0.0, x, 0.0, 1.0})
      raw.positions.push_back(p);
    for (uint32_t k = 0; k < 4; ++k) raw.tets.push_back(b + k);
  }
  Result<TetMesh> mesh = FinishMesh(std::move(raw));
  EXPECT_TRUE(mesh.ok()) << mesh.message();
  return std::move(mesh).value();
}

Camera RowCamera() {
  Camera cam;
  cam.eye = {100, 0.21, 0.23};
  cam.target = {0, 0.21, 0.23};
  cam.fov_deg = 1.0;
  cam.width = cam.height = 24;
  return cam;
}

TEST(OrderAudit, RightOrderOfARowPasses) {
  const TetMesh mesh = Row(6);
  Result<OrderAudit> audit = OrderAudit::Create(mesh);
  ASSERT_TRUE(audit.ok()) << audit.message();
  Result<AuditResult> r = audit->Run({0, 1, 2, 3, 4, 5}, AuditRays::ForCamera(RowCamera()));
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->rays, 24u * 24u);
  EXPECT_GT(r->rays_hit, 20u);
  EXPECT_EQ(r->violating_rays, 0u);
  EXPECT_EQ(r->missing_cells, 0u);
  EXPECT_EQ(r->ambiguous_rays, 0u);
  EXPECT_TRUE(r->examples.empty());
}

TEST(OrderAudit, OneSwappedPairIsCaughtWithTheRightCells) {
  const TetMesh mesh = Row(6);
  Result<OrderAudit> audit = OrderAudit::Create(mesh);
  ASSERT_TRUE(audit.ok()) << audit.message();
  AuditRays rays = AuditRays::ForCamera(RowCamera());
  rays.keep_per_ray = true;
  Result<AuditResult> good = audit->Run({0, 1, 2, 3, 4, 5}, rays);
  Result<AuditResult> bad = audit->Run({0, 1, 3, 2, 4, 5}, rays);  // tets 2 and 3 swapped
  ASSERT_TRUE(good.ok() && bad.ok());
  EXPECT_GT(bad->violating_rays, 0u);
  EXPECT_EQ(bad->violating_pairs, bad->violating_rays);  // one wrong pair per ray
  ASSERT_FALSE(bad->examples.empty());
  ASSERT_LE(bad->examples.size(), 5u);
  for (size_t i = 0; i < bad->examples.size(); ++i) {
    const AuditExample& e = bad->examples[i];
    EXPECT_EQ(e.farther_cell, 2u);  // x = 6: behind tet 3 (x = 9) seen from x = 100
    EXPECT_EQ(e.nearer_cell, 3u);
    EXPECT_EQ(e.farther_rank, 3u);
    EXPECT_EQ(e.nearer_rank, 2u);
    EXPECT_EQ(uint64_t(e.pixel_y * 24 + e.pixel_x), e.ray);
    EXPECT_EQ(bad->per_ray[e.ray].verdict, RayVerdict::kViolating);
    if (i > 0) {
      EXPECT_LT(bad->examples[i - 1].ray, e.ray);
    }
  }
  // The examples are the lowest violating rays.
  uint64_t first = 0;
  while (bad->per_ray[first].verdict != RayVerdict::kViolating) ++first;
  EXPECT_EQ(bad->examples[0].ray, first);
  // Every ray that meets both swapped tets violates, and only those (brute force).
  CameraFrame frame;
  ASSERT_TRUE(MakeCameraFrame(RowCamera(), frame));
  uint64_t both = 0;
  for (uint64_t i = 0; i < bad->rays; ++i) {
    const Vec3 d = frame.Direction(double(i % 24) + 0.5, double(i / 24) + 0.5, 24, 24);
    const BruteRay b = BruteCells(mesh, RowCamera().eye, d, 1e-9);
    ASSERT_FALSE(b.ambiguous);
    const bool has2 = std::count(b.cells.begin(), b.cells.end(), 2u) > 0;
    const bool has3 = std::count(b.cells.begin(), b.cells.end(), 3u) > 0;
    both += has2 && has3;
    EXPECT_EQ(bad->per_ray[i].verdict == RayVerdict::kViolating, has2 && has3) << i;
    EXPECT_EQ(good->per_ray[i].cells, b.cells.size()) << i;
  }
  EXPECT_EQ(bad->violating_rays, both);
}

TEST(OrderAudit, MissingCellsAreCountedOnce) {
  const TetMesh mesh = Row(6);
  Result<OrderAudit> audit = OrderAudit::Create(mesh);
  ASSERT_TRUE(audit.ok());
  Result<AuditResult> r = audit->Run({0, 2, 4, 5}, AuditRays::ForCamera(RowCamera()));
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->missing_cells, 2u);
  EXPECT_EQ(r->missing_examples, (std::vector<uint32_t>{1, 3}));
  EXPECT_EQ(r->violating_rays, 0u);  // pairs are checked between the cells present
  Result<AuditResult> swapped = audit->Run({0, 4, 2, 5}, AuditRays::ForCamera(RowCamera()));
  ASSERT_TRUE(swapped.ok());
  EXPECT_GT(swapped->violating_rays, 0u);  // across the missing tet 3
}

TEST(OrderAudit, ABadOrderIsAnError) {
  const TetMesh mesh = Row(3);
  Result<OrderAudit> audit = OrderAudit::Create(mesh);
  ASSERT_TRUE(audit.ok());
  EXPECT_FALSE(audit->Run({0, 1, 1}, AuditRays::Sphere({10, 0, 0}, 10)).ok());
  EXPECT_FALSE(audit->Run({0, 7}, AuditRays::Sphere({10, 0, 0}, 10)).ok());
  Camera broken = RowCamera();
  broken.target = broken.eye;
  EXPECT_FALSE(audit->Run({0, 1, 2}, AuditRays::ForCamera(broken)).ok());
}

// A camera at `eye` looking at the middle of the mesh, which fills most of the image.
AuditRays LookAtMesh(const TetMesh& mesh, const Vec3& eye, uint32_t w, uint32_t h) {
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (uint32_t v = 0; v < mesh.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k)
      lo[k] = std::min(lo[k], mesh.position(v)[k]), hi[k] = std::max(hi[k], mesh.position(v)[k]);
  Camera cam;
  cam.eye = eye;
  cam.target = Scale(Add(lo, hi), 0.5);
  cam.up = {0.1, 0.2, 1};
  cam.fov_deg =
      2 * std::atan(0.5 * Length(Sub(hi, lo)) / Length(Sub(cam.target, eye))) * 180 / M_PI;
  cam.width = w, cam.height = h;
  return AuditRays::ForCamera(cam);
}

TEST(OrderAudit, AgreesWithBruteForceOnABoxFromOutside) {
  const TetMesh mesh = Load("builtin:box,cells=1000");
  const AuditResult r = CompareWithBruteForce(mesh, RandomOrder(mesh.num_tets(), 1),
                                              LookAtMesh(mesh, {-7.3, 15.1, 4.7}, 64, 48));
  EXPECT_GT(r.rays_hit, r.rays / 3);
  EXPECT_GT(r.violating_rays, r.rays_hit / 2);
  EXPECT_EQ(r.eye_cells, 0u);
}

TEST(OrderAudit, AgreesWithBruteForceOnCheeseFromOutside) {
  const TetMesh mesh = Load("builtin:cheese,cells=6000");
  const AuditResult r = CompareWithBruteForce(mesh, RandomOrder(mesh.num_tets(), 2),
                                              LookAtMesh(mesh, {30.2, -11.9, 25.3}, 48, 40));
  EXPECT_GT(r.rays_hit, r.rays / 3);
  EXPECT_GT(r.violating_rays, r.rays_hit / 2);
}

TEST(OrderAudit, AgreesWithBruteForceOnARealMesh) {
  const TetMesh mesh = Load(test::SharedMesh("spx.inp"));
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (uint32_t v = 0; v < mesh.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k)
      lo[k] = std::min(lo[k], mesh.position(v)[k]), hi[k] = std::max(hi[k], mesh.position(v)[k]);
  const Vec3 eye = Add(hi, Scale(Sub(hi, lo), 0.7));
  const AuditResult r = CompareWithBruteForce(
      mesh, RandomOrder(mesh.num_tets(), 3), LookAtMesh(mesh, eye, 37, 29));  // partial 4 x 4 tiles
  EXPECT_GT(r.rays_hit, r.rays / 8);
  EXPECT_GT(r.violating_rays, r.rays_hit / 2);
}

TEST(OrderAudit, AgreesWithBruteForceAcrossANonconformingCrack) {
  const TetMesh mesh = test::CrackMesh();
  for (const Vec3& eye : {Vec3{0.35, 2.5, 0.45}, Vec3{0.65, -2.5, 0.3}}) {
    const AuditResult r = CompareWithBruteForce(mesh, RandomOrder(mesh.num_tets(), 13),
                                                LookAtMesh(mesh, eye, 40, 40));
    EXPECT_GT(r.violating_rays, 100u);
    EXPECT_EQ(r.ambiguous_rays, 0u);
  }
}

// Far away, float coordinates relative to the eye lose most of their bits: Embree misses
// faces near edges, and walking the mesh in double precision fills the gaps.
TEST(OrderAudit, FarEyeIsRepairedByWalking) {
  const TetMesh mesh = Load("builtin:box,cells=1000");
  const AuditResult r = CompareWithBruteForce(mesh, RandomOrder(mesh.num_tets(), 14),
                                              LookAtMesh(mesh, {3.1e4, 2.3e4, 1.7e4}, 64, 64));
  EXPECT_GT(r.walked_rays, 0u);
  EXPECT_GT(r.violating_rays, r.rays_hit / 2);
}

TEST(OrderAudit, EyeInsideACell) {
  const TetMesh mesh = Load("builtin:box,cells=1000");
  // The centroid of the tet nearest the middle of the box: an interior cell.
  auto centroid = [&](uint32_t t) {
    Vec3 c{0, 0, 0};
    for (int k = 0; k < 4; ++k) {
      const double* p = mesh.position(mesh.tet(t)[k]);
      c = Add(c, Scale(Vec3{p[0], p[1], p[2]}, 0.25));
    }
    return c;
  };
  const Vec3 middle{2.1, 1.9, 5.2};
  uint32_t t = 0;
  for (uint32_t u = 1; u < mesh.num_tets(); ++u)
    if (Length(Sub(centroid(u), middle)) < Length(Sub(centroid(t), middle))) t = u;
  const Vec3 eye = centroid(t);
  std::vector<uint32_t> order = RandomOrder(mesh.num_tets(), 4);
  AuditResult r = CompareWithBruteForce(mesh, order, AuditRays::Sphere(eye, 2000));
  EXPECT_EQ(r.eye_cells, 1u);
  EXPECT_EQ(r.rays_hit, r.rays);
  for (const RayOutcome& o : r.per_ray)
    if (o.verdict != RayVerdict::kAmbiguous) {
      EXPECT_GE(o.cells, 2u);  // the eye's cell, then more
    }

  // The eye's cell is in front of everything: putting it first (farthest) breaks every ray.
  order.erase(std::find(order.begin(), order.end(), t));
  order.insert(order.begin(), t);
  Result<OrderAudit> audit = OrderAudit::Create(mesh);
  ASSERT_TRUE(audit.ok());
  Result<AuditResult> first = audit->Run(order, AuditRays::Sphere(eye, 2000));
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first->violating_rays + first->ambiguous_rays, first->rays);
  EXPECT_EQ(first->examples.at(0).nearer_cell, mesh.tet_input[t]);
  EXPECT_EQ(first->examples.at(0).nearer_rank, 0u);
}

TEST(OrderAudit, EyeOnAFaceBetweenTwoCells) {
  const TetMesh mesh = Load("builtin:box,cells=1000");  // integer grid: z = 4 is a plane of faces
  const AuditResult r = CompareWithBruteForce(mesh, RandomOrder(mesh.num_tets(), 5),
                                              AuditRays::Sphere({2.31, 1.62, 4.0}, 2000));
  EXPECT_EQ(r.eye_cells, 2u);
}

TEST(OrderAudit, EyeOnAnEdgeAndOnAVertex) {
  const TetMesh mesh = Load("builtin:box,cells=1000");
  const AuditResult edge = CompareWithBruteForce(mesh, RandomOrder(mesh.num_tets(), 10),
                                                 AuditRays::Sphere({2, 1, 4.5}, 2000));
  EXPECT_GE(edge.eye_cells, 4u);
  const AuditResult vertex = CompareWithBruteForce(mesh, RandomOrder(mesh.num_tets(), 11),
                                                   AuditRays::Sphere({2, 2, 5}, 2000));
  EXPECT_GE(vertex.eye_cells, 12u);
  // On the hull: half the rays leave the box at once.
  const AuditResult hull = CompareWithBruteForce(mesh, RandomOrder(mesh.num_tets(), 12),
                                                 AuditRays::Sphere({0, 1.37, 4.61}, 2000));
  EXPECT_EQ(hull.eye_cells, 1u);
  EXPECT_GT(hull.rays - hull.rays_hit, 800u);
}

// A point in a cavity of the cheese: a gap between cells along a line through the box.
bool FindCavityPoint(const TetMesh& mesh, Vec3* point) {
  for (double y = 0.3712; y < 30; y += 0.5331)  // off the grid planes
    for (double z = 0.4137; z < 30; z += 0.5917) {
      const BruteRay b = BruteCells(mesh, {-1, y, z}, {1, 0, 0}, 1e-9);
      if (b.ambiguous) continue;
      for (size_t i = 0; i + 1 < b.spans.size(); ++i)
        if (b.spans[i + 1].first - b.spans[i].second > 0.5) {
          *point = {-1 + (b.spans[i].second + b.spans[i + 1].first) / 2, y, z};
          return true;
        }
    }
  return false;
}

TEST(OrderAudit, EyeInsideACavity) {
  const TetMesh mesh = Load("builtin:cheese,cells=8000");
  Vec3 eye;
  ASSERT_TRUE(FindCavityPoint(mesh, &eye));
  const AuditResult r =
      CompareWithBruteForce(mesh, RandomOrder(mesh.num_tets(), 6), AuditRays::Sphere(eye, 2000));
  EXPECT_EQ(r.eye_cells, 0u);
  EXPECT_EQ(r.rays_hit, r.rays);  // the cavity is closed: every ray meets its wall
  EXPECT_GT(r.violating_rays, 0u);
}

TEST(OrderAudit, DeterministicForAnyThreadCount) {
  const TetMesh mesh = Load("builtin:cheese,cells=6000");
  Result<OrderAudit> audit = OrderAudit::Create(mesh);
  ASSERT_TRUE(audit.ok());
  const std::vector<uint32_t> order = RandomOrder(mesh.num_tets(), 8);
  const AuditRays rays = AuditRays::Sphere({29.5, 31.2, -12.4}, 5000);
  Result<AuditResult> many = audit->Run(order, rays);
  Result<AuditResult> one = [&] {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    return audit->Run(order, rays);
  }();
  ASSERT_TRUE(many.ok() && one.ok());
  EXPECT_EQ(many->violating_rays, one->violating_rays);
  EXPECT_EQ(many->violating_pairs, one->violating_pairs);
  EXPECT_EQ(many->ambiguous_rays, one->ambiguous_rays);
  EXPECT_EQ(many->rays_hit, one->rays_hit);
  ASSERT_EQ(many->examples.size(), one->examples.size());
  for (size_t i = 0; i < many->examples.size(); ++i) {
    EXPECT_EQ(many->examples[i].ray, one->examples[i].ray);
    EXPECT_EQ(many->examples[i].farther_cell, one->examples[i].farther_cell);
    EXPECT_EQ(many->examples[i].nearer_cell, one->examples[i].nearer_cell);
  }
}

TEST(OrderAudit, ReusableAcrossEyesAndConcurrentRuns) {
  const TetMesh mesh = Load("builtin:box,cells=3000");
  Result<OrderAudit> audit = OrderAudit::Create(mesh);
  ASSERT_TRUE(audit.ok());
  const std::vector<uint32_t> order = RandomOrder(mesh.num_tets(), 9);
  const AuditRays a = AuditRays::Sphere({-5.5, 3.3, 7.1}, 3000),
                  b = AuditRays::Sphere({4.4, 5.2, 3.9}, 3000);
  Result<AuditResult> a1 = audit->Run(order, a), b1 = audit->Run(order, b),
                      a2 = audit->Run(order, a);
  ASSERT_TRUE(a1.ok() && b1.ok() && a2.ok());
  EXPECT_EQ(a1->violating_rays, a2->violating_rays);
  EXPECT_EQ(a1->violating_pairs, a2->violating_pairs);
  EXPECT_NE(a1->violating_pairs, b1->violating_pairs);
  std::vector<Result<AuditResult>> concurrent(4, Status::Error("not run"));
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i)
    threads.emplace_back([&, i] { concurrent[i] = audit->Run(order, i % 2 ? b : a); });
  for (std::thread& t : threads) t.join();
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(concurrent[i].ok()) << concurrent[i].message();
    EXPECT_EQ(concurrent[i]->violating_pairs, (i % 2 ? b1 : a1)->violating_pairs);
    EXPECT_EQ(concurrent[i]->ambiguous_rays, (i % 2 ? b1 : a1)->ambiguous_rays);
  }
}

// --- `xmpvo audit` ---

using test::CmdResult;
using test::Xmpvo;

class AuditCli : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::TempDir();
    mesh_ = dir_ + "/audit_row.node";
    ASSERT_TRUE(SaveMesh(Row(6), mesh_).ok());
    good_ = Write("audit_good.txt", "# farthest first\n0\n1\n2\n3\n4\n5\n");
    bad_ = Write("audit_bad.txt", "0\n1\n3\n2\n4\n5\n");
  }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path) << text;
    return path;
  }
  std::string Camera() const {
    return " --eye 100,0.21,0.23 --target 0,0.21,0.23 --fov 1 --size 24x24";
  }
  std::string dir_, mesh_, good_, bad_;
};

TEST_F(AuditCli, RightOrderExitsZeroWithTheJsonContract) {
  CmdResult r = Xmpvo("audit " + mesh_ + " --order " + good_ + Camera() + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* key : {"rays", "rays_hit", "violating_rays", "violating_pairs", "ambiguous_rays",
                          "missing_cells", "audit_ms", "examples"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["rays"].get<int>(), 576);
  EXPECT_EQ(j["violating_rays"].get<int>(), 0);
  EXPECT_TRUE(j["examples"].empty());
}

TEST_F(AuditCli, WrongOrderExitsThreeAndNamesTheCells) {
  CmdResult r = Xmpvo("audit " + mesh_ + " --order " + bad_ + Camera() + " --json");
  ASSERT_EQ(r.status, 3) << r.out;
  nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["violating_rays"].get<int>(), 0);
  ASSERT_FALSE(j["examples"].empty());
  EXPECT_EQ(j["examples"][0]["farther_cell"].get<int>(), 2);
  EXPECT_EQ(j["examples"][0]["nearer_cell"].get<int>(), 3);
  EXPECT_EQ(j["examples"][0]["pixel"].size(), 2u);
  CmdResult text = Xmpvo("audit " + mesh_ + " --order " + bad_ + Camera());
  EXPECT_EQ(text.status, 3);
  EXPECT_NE(text.out.find("FAIL"), std::string::npos);
  // Sphere rays from the same side see the same mistake.
  EXPECT_EQ(
      Xmpvo("audit " + mesh_ + " --order " + bad_ + " --eye 20,0.21,0.23 --rays 20000").status, 3);
  EXPECT_EQ(
      Xmpvo("audit " + mesh_ + " --order " + good_ + " --eye 20,0.21,0.23 --rays 20000").status, 0);
}

TEST_F(AuditCli, BadInputExitsTwo) {
  const std::string base = "audit " + mesh_ + " --order " + good_;
  CmdResult eye = Xmpvo(base + " --eye 1,2", true);
  EXPECT_EQ(eye.status, 2);
  EXPECT_NE(eye.out.find("expected X,Y,Z"), std::string::npos) << eye.out;
  EXPECT_EQ(Xmpvo(base + " --eye 1,2,3,4").status, 2);
  EXPECT_EQ(Xmpvo(base + " --eye 1,a,3").status, 2);
  EXPECT_EQ(Xmpvo(base + " --rays 100").status, 2);             // without --eye a camera frames
  EXPECT_EQ(Xmpvo(base + " --target 0,0,0").status, 2);         // --target needs --eye
  EXPECT_EQ(Xmpvo(base + " --view +x --eye 1,2,3").status, 2);  // --view frames: no --eye
  CmdResult size = Xmpvo(base + " --eye 100,0,0 --target 0,0,0 --size 640by360", true);
  EXPECT_EQ(size.status, 2);
  EXPECT_NE(size.out.find("WxH"), std::string::npos) << size.out;
  EXPECT_EQ(Xmpvo(base + " --eye 100,0,0 --target 0,0,0 --size 0x360").status, 2);
  EXPECT_EQ(Xmpvo(base + " --eye 100,0,0 --size 64x64").status, 2);  // a camera needs --target
  EXPECT_EQ(Xmpvo(base + " --eye 100,0,0 --fov 30").status, 2);
  EXPECT_EQ(Xmpvo(base + " --eye 100,0,0 --target 0,0,0 --fov 190").status, 2);
  EXPECT_EQ(Xmpvo(base + " --eye 0,0,5 --target 0,0,0").status, 2);  // up parallel to the view
  EXPECT_EQ(Xmpvo(base + " --eye 1,1,1 --target 1,1,1").status, 2);
  EXPECT_EQ(Xmpvo(base + " --eye 100,0,0 --target 0,0,0 --rays 10").status, 2);  // conflict
  EXPECT_EQ(Xmpvo(base + " --eye 100,0,0 --rays 0").status, 2);
  EXPECT_EQ(Xmpvo("audit " + mesh_ + " --eye 100,0,0").status, 2);  // no order
  CmdResult order = Xmpvo(
      "audit " + mesh_ + " --order " + Write("audit_dup.txt", "0\n1\n0\n") + " --eye 9,0,0", true);
  EXPECT_EQ(order.status, 2);
  EXPECT_NE(order.out.find("audit_dup.txt:3:"), std::string::npos) << order.out;
  EXPECT_EQ(Xmpvo("audit /nonexistent.vtk --order " + good_ + " --eye 1,2,3").status, 2);
}

TEST_F(AuditCli, ListedInHelp) {
  CmdResult r = Xmpvo("--help");
  EXPECT_NE(r.out.find("audit"), std::string::npos);
  CmdResult h = Xmpvo("audit --help");
  EXPECT_EQ(h.status, 0);
  EXPECT_NE(h.out.find("--rays N"), std::string::npos);
}

}  // namespace
}  // namespace xmpvo
