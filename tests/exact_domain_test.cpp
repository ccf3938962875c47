// SPDX-License-Identifier: Apache-2.0
// The exact predicates' domain end to end (predicates.h): coordinates inside it give the
// same orders at any power-of-two scale (such a scaling keeps every sign), coordinates
// outside are refused where meshes enter, and each sort counts its own exact fallbacks
// even when sorts run concurrently.
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/parallel_invoke.h>

#include "engine/geometry/predicates.h"
#include "engine/mesh/raw_mesh.h"
#include "engine/mesh/topology.h"
#include "engine/scene/scene.h"
#include "engine/sort/visibility_sorter.h"

namespace xmpvo {
namespace {

RawMesh Scaled(const std::string& scene, double factor) {
  Result<RawMesh> raw = MakeScene(std::string_view(scene).substr(8));  // after "builtin:"
  EXPECT_TRUE(raw.ok()) << raw.message();
  RawMesh r = raw.ok() ? std::move(raw).value() : RawMesh{};
  for (double& x : r.positions) x *= factor;
  r.source = scene + " scaled";
  return r;
}

std::vector<uint32_t> XmpvoOrder(const TetMesh& mesh, const Vec3& eye, uint64_t* fallbacks) {
  Result<Topology> topo = BuildTopology(mesh);
  EXPECT_TRUE(topo.ok());
  if (!topo.ok()) return {};
  SortParams params;
  const SortResult r = MakeSorter(mesh, topo.value(), params)->Sort(View{eye, std::nullopt});
  if (fallbacks) *fallbacks = r.stats.exact_fallbacks;
  return r.order;
}

TEST(ExactDomain, RangeEndsAreInclusiveAndStated) {
  EXPECT_TRUE(InExactRange(0.0));
  EXPECT_TRUE(InExactRange(-0.0));
  EXPECT_TRUE(InExactRange(kMinExactCoordinate));
  EXPECT_TRUE(InExactRange(-kMaxExactCoordinate));
  EXPECT_FALSE(InExactRange(std::nextafter(kMinExactCoordinate, 0.0)));
  EXPECT_FALSE(InExactRange(std::nextafter(kMaxExactCoordinate, INFINITY)));
  EXPECT_FALSE(InExactRange(1e305));
  EXPECT_FALSE(InExactRange(NAN));
  EXPECT_FALSE(InExactRange(INFINITY));
  EXPECT_STREQ(ExactRangeProblem(1.0), "");
  EXPECT_NE(std::string(ExactRangeProblem(1e300)).find("2^250"), std::string::npos);
  EXPECT_NE(std::string(ExactRangeProblem(1e-300)).find("2^-250"), std::string::npos);
}

// Orient3d's exact stages at the ends of the domain: a nearly flat tet scaled by powers of
// two up to the ends keeps its sign (outside, products of three differences would
// overflow or underflow: 2^340 cubed, 2^-345 cubed).
TEST(ExactDomain, Orient3dKeepsItsSignAtTheEndsOfTheDomain) {
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    double p[4][3];
    for (auto& q : p)
      for (double& x : q) x = u(rng);
    // d on the plane of a, b, c up to rounding: the exact stages decide.
    const double s = u(rng), t = u(rng);
    for (int k = 0; k < 3; ++k) p[3][k] = p[0][k] + s * (p[1][k] - p[0][k]) + t * (p[2][k] - p[0][k]);
    const int sign = Orient3d(p[0], p[1], p[2], p[3]);
    for (int e : {-248, -200, -100, 100, 200, 248}) {
      double q[4][3];
      for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k) q[i][k] = std::ldexp(p[i][k], e);
      ASSERT_EQ(Orient3d(q[0], q[1], q[2], q[3]), sign) << "trial " << trial << ", 2^" << e;
    }
  }
}

TEST(ExactDomain, FinishMeshRefusesCoordinatesOutsideNamingTheVertex) {
  for (double factor : {std::ldexp(1.0, 340), std::ldexp(1.0, -345), 1e305 / 3}) {
    Result<TetMesh> m = FinishMesh(Scaled("builtin:box,cells=1000", factor));
    ASSERT_FALSE(m.ok()) << factor;
    EXPECT_EQ(m.message().rfind("builtin:box,cells=1000 scaled: vertex ", 0), 0u) << m.message();
    EXPECT_NE(m.message().find("exact predicates"), std::string::npos) << m.message();
  }
}

// Power-of-two scalings inside the domain keep every sign, hence the very same order.
TEST(ExactDomain, OrdersAreTheSameAtEveryPowerOfTwoScaleInside) {
  const std::string scene = "builtin:cheese,cells=3000";
  const Vec3 eye{2.37, -3.11, 1.73};
  Result<TetMesh> base = FinishMesh(Scaled(scene, 1.0));
  ASSERT_TRUE(base.ok()) << base.message();
  const std::vector<uint32_t> reference = XmpvoOrder(base.value(), eye, nullptr);
  ASSERT_EQ(reference.size(), base->num_tets());
  for (int e : {-240, -120, 120, 240}) {
    Result<TetMesh> m = FinishMesh(Scaled(scene, std::ldexp(1.0, e)));
    ASSERT_TRUE(m.ok()) << m.message();
    const Vec3 scaled_eye{std::ldexp(eye[0], e), std::ldexp(eye[1], e), std::ldexp(eye[2], e)};
    EXPECT_EQ(XmpvoOrder(m.value(), scaled_eye, nullptr), reference) << "2^" << e;
  }
}

// Two sorts with different fallback counts, run concurrently many times: each reports
// its own count, as when run alone (a process-wide counter would mix them).
TEST(ExactDomain, ExactFallbacksAreCountedPerSort) {
  Result<TetMesh> m = FinishMesh(Scaled("builtin:cheese,cells=6000", 1.0));
  ASSERT_TRUE(m.ok());
  Result<Topology> topo = BuildTopology(m.value());
  ASSERT_TRUE(topo.ok());
  const std::unique_ptr<VisibilitySorter> sorter = MakeSorter(m.value(), topo.value(), {});
  // Integer eyes on the grid's planes need many exact decisions; an irrational one few.
  const View a{{3, 0, 5}, std::nullopt}, b{{2.718281828, -3.14159265, 1.41421356}, std::nullopt};
  const uint64_t alone_a = sorter->Sort(a).stats.exact_fallbacks;
  const uint64_t alone_b = sorter->Sort(b).stats.exact_fallbacks;
  ASSERT_NE(alone_a, alone_b);
  ASSERT_GT(alone_a, 0u);
  for (int i = 0; i < 8; ++i) {
    uint64_t fa = 0, fb = 0;
    tbb::parallel_invoke([&] { fa = sorter->Sort(a).stats.exact_fallbacks; },
                         [&] { fb = sorter->Sort(b).stats.exact_fallbacks; });
    EXPECT_EQ(fa, alone_a) << i;
    EXPECT_EQ(fb, alone_b) << i;
  }
}

// Seeded fuzz: whole meshes and single vertices scaled by random powers of two from
// 2^-1074 to 2^1023 (plus a few huge offsets): FinishMesh refuses what leaves the domain,
// BuildTopology what got tangled (it once reached a CHECK in the traversal), and whatever
// both accept sorts to a complete order (a CHECK would abort the whole suite).
TEST(ExactDomain, FuzzedCoordinatesAreRefusedOrSorted) {
  std::mt19937 rng(341);
  int refused = 0, sorted = 0;
  for (int round = 0; round < 60; ++round) {
    RawMesh raw = Scaled("builtin:cheese,cells=1000", 1.0);
    auto exponent = [&](int lo, int hi) { return lo + int(rng() % uint32_t(hi - lo + 1)); };
    if (round % 3 == 0) {  // the whole mesh by one power of two, mostly inside the domain
      const int e = round % 2 ? exponent(-1074, 1023) : exponent(-300, 300);
      for (double& x : raw.positions) x = std::ldexp(x, e);
    } else {  // a few vertices moved far (a distorted, maybe tangled mesh)
      const int wide = round % 3 == 1 ? 200 : 1074;
      for (int i = 0; i < 4; ++i) {
        const size_t v = rng() % raw.num_vertices();
        const int e = exponent(-wide, wide);
        for (int k = 0; k < 3; ++k) raw.positions[3 * v + k] = std::ldexp(raw.positions[3 * v + k], e);
      }
    }
    if (round % 5 == 0) raw.positions[rng() % raw.positions.size()] += 1e305 * double(rng() % 3);
    Result<TetMesh> m = FinishMesh(std::move(raw));
    if (!m.ok()) {
      ++refused;
      EXPECT_NE(m.message().find("vertex"), std::string::npos) << m.message();
      continue;
    }
    Result<Topology> topo = BuildTopology(m.value());
    if (!topo.ok()) {  // a moved vertex folds cells over their shared faces
      ++refused;
      EXPECT_NE(topo.message().find("tangled mesh: cells "), std::string::npos) << topo.message();
      continue;
    }
    const SortResult r =
        MakeSorter(m.value(), topo.value(), {})->Sort(View{{1.5, -2.25, 3.125}, std::nullopt});
    EXPECT_EQ(r.order.size(), m->num_tets()) << round;
    ++sorted;
  }
  EXPECT_GT(refused, 10);
  EXPECT_GT(sorted, 5);
}

}  // namespace
}  // namespace xmpvo
