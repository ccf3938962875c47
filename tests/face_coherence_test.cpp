// SPDX-License-Identifier: Apache-2.0
// Coherent sorting is exact on every frame: FaceCoherence's masks equal ClassifyFaces' for
// the same eye and frustum, and SortAlong's orders and counters equal Sort's, along random
// paths through cavities, across face planes, along a face plane, through mesh vertices,
// jumping, and through the cycle scene's cycles appearing and disappearing; every frame of
// the sorter paths is audited.
#include "engine/sort/face_coherence.h"

#include <gtest/gtest.h>

#include "engine/sort/face_sides.h"
#include "sort_test_util.h"

namespace xmpvo {
namespace {

using test::GetMesh;
using test::LoadedMesh;

Vec3 Lerp(const Vec3& a, const Vec3& b, double s) { return Add(a, Scale(Sub(b, a), s)); }

Vec3 Vertex(const TetMesh& mesh, uint32_t v) {
  return {mesh.position(v)[0], mesh.position(v)[1], mesh.position(v)[2]};
}

// Classifies every eye with one FaceCoherence and from scratch; masks must be equal.
// Returns the faces rechecked, summed (to see that reuse happened).
// With `cameras` (one per eye), each eye's frustum.
uint64_t ExpectSameMasks(const LoadedMesh& m, const std::vector<Vec3>& eyes,
                         bool with_camera = false, const std::vector<Camera>* cameras = nullptr) {
  FaceCoherence coherent(m.mesh, m.topo);
  uint64_t rechecked_total = 0;
  for (size_t i = 0; i < eyes.size(); ++i) {
    std::vector<uint8_t> visible;
    if (cameras) {
      CellsInFrustum(m.mesh, (*cameras)[i], visible);
      with_camera = true;
    } else if (with_camera) {
      Camera c = test::AimedCamera(m, eyes[i], 16);
      c.fov_deg = 30;  // narrower than the mesh: some cells outside
      CellsInFrustum(m.mesh, c, visible);
    }
    const std::vector<uint8_t>* vis = with_camera ? &visible : nullptr;
    std::vector<uint8_t> expected, got;
    uint64_t f0 = 0, f1 = 0, rechecked = 0;
    const uint64_t arcs = ClassifyFaces(m.mesh, m.topo, eyes[i], expected, f0, vis);
    EXPECT_EQ(coherent.Classify(eyes[i], vis, got, f1, rechecked), arcs) << "eye " << i;
    EXPECT_TRUE(got == expected) << m.spec << ": masks differ at eye " << i << " "
                                 << test::EyeText(eyes[i]);
    if (got != expected) return rechecked_total;
    rechecked_total += rechecked;
  }
  return rechecked_total;
}

uint64_t InteriorTetFaces(const LoadedMesh& m) {
  uint64_t n = 0;
  for (uint32_t nb : m.topo.tet_neighbor) n += nb != kNoCell;
  return n;
}

TEST(FaceCoherence, SmallStepsAcrossFacePlanesReuseAndMatch) {
  const LoadedMesh* m = GetMesh("builtin:cheese,cells=3000");
  ASSERT_NE(m, nullptr);
  // From outside into the mesh and through it: thousands of face planes crossed.
  const Vec3 a = Add(m->hi, Scale(Sub(m->hi, m->lo), 0.3)), b = m->Centre();
  std::vector<Vec3> eyes;
  for (int i = 0; i <= 60; ++i) eyes.push_back(Lerp(a, b, i / 60.0));
  const uint64_t rechecked = ExpectSameMasks(*m, eyes);
  // Reuse happened: far fewer faces than 61 full classifications (a tet is evaluated with
  // its four faces when one of them may have flipped; this mesh's tets are large, ~1/14 of
  // its diagonal, against steps of 1.3% of it).
  EXPECT_LT(rechecked, 61 * InteriorTetFaces(*m) / 2);
  ExpectSameMasks(*m, eyes, /*with_camera=*/true);
}

TEST(FaceCoherence, RandomPathsThroughCavitiesMatch) {
  const LoadedMesh* m = GetMesh("builtin:cheese,cells=3000");
  ASSERT_NE(m, nullptr);
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    std::optional<Vec3> start = test::EyeInVoid(*m, seed), end = test::EyeInVoid(*m, seed + 10);
    ASSERT_TRUE(start && end);
    test::TestRng rng(seed);
    std::vector<Vec3> eyes;
    Vec3 e = *start;
    for (int i = 0; i < 30; ++i) {
      // Towards the other cavity with a random wobble; sometimes a jump back.
      e = Lerp(e, *end, 0.08);
      for (int k = 0; k < 3; ++k) e[k] += (rng.Uniform() - 0.5) * 0.02 * m->Diagonal();
      eyes.push_back(i == 20 ? *start : e);
    }
    ExpectSameMasks(*m, eyes);
  }
}

TEST(FaceCoherence, AlongAFacePlaneAndThroughVertices) {
  // builtin:box is a structured grid: its faces lie in planes x, y or z = const, so an eye
  // with such a coordinate lies exactly in many face planes (those faces give no arc).
  const LoadedMesh* m = GetMesh("builtin:box,cells=3000");
  ASSERT_NE(m, nullptr);
  const TetMesh& mesh = m->mesh;
  const Vec3 v0 = Vertex(mesh, mesh.tet(0)[0]);
  std::vector<Vec3> in_plane;
  for (int i = 0; i <= 20; ++i)
    in_plane.push_back(
        {v0[0], m->lo[1] - 1 + i * 0.15 * m->Diagonal(), m->hi[2] * 0.37 + i * 0.01});
  ExpectSameMasks(*m, in_plane);
  // Through mesh vertices (every face around them has the eye in its plane) and between.
  std::vector<Vec3> vertices;
  for (uint32_t t = 0; t < mesh.num_tets(); t += mesh.num_tets() / 15) {
    const Vec3 v = Vertex(mesh, mesh.tet(t)[1]);
    if (!vertices.empty()) vertices.push_back(Lerp(vertices.back(), v, 0.5));
    vertices.push_back(v);
  }
  ExpectSameMasks(*m, vertices);
  ExpectSameMasks(*m, vertices, /*with_camera=*/true);
}

// Tets outside the frustum are not evaluated and stay stale until an eye sees them: a
// camera that turns around as it moves makes cells leave and re-enter the frustum, with
// planes crossed while they were out of sight.
TEST(FaceCoherence, CellsLeavingAndReenteringTheFrustumMatch) {
  const LoadedMesh* m = GetMesh("builtin:cheese,cells=3000");
  ASSERT_NE(m, nullptr);
  const Vec3 a = Lerp(m->lo, m->hi, 0.2), b = Lerp(m->lo, m->hi, 0.8);
  std::vector<Vec3> eyes;
  std::vector<Camera> cameras;
  uint64_t hidden_total = 0;
  for (int i = 0; i <= 40; ++i) {
    Camera c;
    c.eye = Lerp(a, b, i / 40.0);
    const double yaw = 0.7 * i;  // ~40 degrees a frame
    c.target = Add(c.eye, {std::cos(yaw), std::sin(yaw), 0.1});
    c.up = {0, 0, 1};
    c.fov_deg = 50;
    c.width = c.height = 16;
    std::vector<uint8_t> visible;
    hidden_total += CellsInFrustum(m->mesh, c, visible);
    eyes.push_back(c.eye);
    cameras.push_back(c);
  }
  EXPECT_GT(hidden_total, 41u * m->mesh.num_tets() / 4);  // many cells out of view
  const uint64_t rechecked = ExpectSameMasks(*m, eyes, false, &cameras);
  EXPECT_LT(rechecked, 41 * InteriorTetFaces(*m) / 2);
}

// SortAlong against Sort, frame by frame, one state along the whole path; every frame audited.
void ExpectSameOrders(const LoadedMesh& m, const std::vector<Vec3>& eyes, bool expect_cycles) {
  for (const SortParams& p : {test::Params(SortMethod::kXmpvo), test::Params(SortMethod::kMpvo)}) {
    SCOPED_TRACE(test::ParamsText(p));
    std::unique_ptr<VisibilitySorter> sorter = MakeSorter(m.mesh, m.topo, p);
    std::unique_ptr<SortState> state = sorter->NewState();
    ASSERT_NE(state, nullptr);
    bool saw_cycle = false, saw_acyclic = false;
    for (size_t i = 0; i < eyes.size(); ++i) {
      View view;
      view.eye = eyes[i];
      if (i % 2) view.camera = test::AimedCamera(m, eyes[i], 24);
      const SortResult scratch = sorter->Sort(view);
      const SortResult along = sorter->SortAlong(view, state.get());
      ASSERT_EQ(along.order, scratch.order) << "frame " << i << " " << test::EyeText(eyes[i]);
      EXPECT_EQ(along.stats.mpvo_arcs, scratch.stats.mpvo_arcs);
      EXPECT_EQ(along.stats.boundary_arcs, scratch.stats.boundary_arcs);
      EXPECT_EQ(along.stats.cycles, scratch.stats.cycles);
      (scratch.stats.cycles ? saw_cycle : saw_acyclic) = true;
      if (p.method != SortMethod::kXmpvo) continue;
      const AuditRays rays =
          view.camera ? AuditRays::ForCamera(*view.camera) : test::RaysFor(m, eyes[i], 4000, 48);
      const std::optional<AuditResult> a = test::RunAudit(m, along.order, rays);
      ASSERT_TRUE(a);
      if (!scratch.stats.cycles) {
        EXPECT_EQ(a->violating_rays, 0u) << "frame " << i << ": " << test::AuditText(*a);
      }
    }
    if (expect_cycles && p.method == SortMethod::kXmpvo) {
      EXPECT_TRUE(saw_cycle && saw_acyclic) << "the path should pass cycles and clear views";
    }
  }
}

TEST(CoherentSort, OrdersEqualFromScratchAlongPathsThroughCavities) {
  const LoadedMesh* m = GetMesh("builtin:cheese,cells=3000");
  ASSERT_NE(m, nullptr);
  std::optional<Vec3> cavity = test::EyeInVoid(*m, 3);
  ASSERT_TRUE(cavity);
  const Vec3 outside = Add(m->hi, Scale(Sub(m->hi, m->lo), 0.4));
  std::vector<Vec3> eyes;
  for (int i = 0; i <= 24; ++i) eyes.push_back(Lerp(outside, *cavity, i / 24.0));
  eyes.push_back(Lerp(m->lo, m->hi, -0.5));  // a jump: the state starts again
  for (int i = 0; i <= 6; ++i) eyes.push_back(Lerp(Lerp(m->lo, m->hi, -0.5), *cavity, i / 6.0));
  ExpectSameOrders(*m, eyes, false);
}

TEST(CoherentSort, CyclesAppearAndDisappearAlongThePath) {
  // Four copies of the cycle scene: cyclic seen from above, acyclic from the side.
  const LoadedMesh* m = GetMesh("builtin:cycle,cells=12", false);
  ASSERT_NE(m, nullptr);
  const Vec3 c = m->Centre();
  const double r = m->Diagonal();
  std::vector<Vec3> eyes;
  for (int i = 0; i <= 16; ++i) {
    const double a = M_PI / 2 * i / 16;  // from above to the side and back
    eyes.push_back(Add(c, {0.01 * r, r * std::sin(a), 4 * r * std::cos(a) + 0.1 * r}));
  }
  for (int i = 15; i >= 0; --i) eyes.push_back(eyes[size_t(i)]);
  ExpectSameOrders(*m, eyes, true);
}

// A state may serve any views in any order (VisibilitySorter::SortAlong): one state
// alternating between two paths through different cavities jumps across the mesh every
// frame, so most cells expire at each eye while some keep masks from two frames back.
TEST(CoherentSort, OneStateAlternatingBetweenTwoPathsMatchesScratch) {
  const LoadedMesh* m = GetMesh("builtin:cheese,cells=3000");
  ASSERT_NE(m, nullptr);
  std::optional<Vec3> a = test::EyeInVoid(*m, 5), b = test::EyeInVoid(*m, 17);
  ASSERT_TRUE(a && b);
  const Vec3 out_a = Lerp(m->lo, m->hi, -0.4), out_b = Lerp(m->lo, m->hi, 1.3);
  std::vector<Vec3> eyes;
  for (int i = 0; i <= 10; ++i) {
    eyes.push_back(Lerp(out_a, *a, i / 10.0));
    eyes.push_back(Lerp(*b, out_b, i / 10.0));
  }
  ExpectSameMasks(*m, eyes);
  ExpectSameOrders(*m, eyes, false);
}

}  // namespace
}  // namespace xmpvo
