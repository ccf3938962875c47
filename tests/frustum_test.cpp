// SPDX-License-Identifier: Apache-2.0
// Cells outside a camera's frustum are not modelled, and never wrongly so.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/audit/order_audit.h"
#include "engine/io/mesh_io.h"
#include "engine/sort/boundary_arcs.h"
#include "engine/sort/face_sides.h"
#include "engine/sort/visibility_sorter.h"

namespace xmpvo {
namespace {

TEST(Frustum, CullsOnlyCellsNoPixelRayMeets) {
  Result<TetMesh> mesh = LoadMesh("builtin:cheese,cells=20000");
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  Result<Topology> topo = BuildTopology(mesh.value());
  ASSERT_TRUE(topo.ok());
  Result<OrderAudit> audit = OrderAudit::Create(mesh.value());
  ASSERT_TRUE(audit.ok()) << audit.message();
  std::unique_ptr<VisibilitySorter> sorter = MakeSorter(mesh.value(), topo.value(), SortParams{});
  struct Case {
    Vec3 eye, target;
    double fov;
    bool expect_culling;
  };
  const Case cases[] = {
      {{5.3, 6.1, 7.7}, {8, 8, 3}, 40, true},          // inside, looking at a corner of the block
      {{7.1, 7.2, 7.3}, {0, 0, 0}, 20, true},          // inside, narrow
      {{60.3, 47.1, 55.7}, {7.5, 7.5, 8}, 60, false},  // outside, the whole mesh in view
  };
  for (const Case& c : cases) {
    Camera cam;
    cam.eye = c.eye;
    cam.target = c.target;
    cam.fov_deg = c.fov;
    cam.width = 96;
    cam.height = 64;
    std::vector<uint8_t> visible;
    const uint32_t hidden = CellsInFrustum(mesh.value(), cam, visible);
    EXPECT_EQ(hidden > 0, c.expect_culling) << hidden;
    View view;
    view.eye = c.eye;
    view.camera = cam;
    const SortResult r = sorter->Sort(view);
    EXPECT_EQ(r.stats.skipped_cells, hidden);
    ASSERT_EQ(r.order.size(), mesh->num_tets());
    // Every cell a pixel ray meets must be visible, and the order exact for those rays.
    AuditRays rays = AuditRays::ForCamera(cam);
    rays.keep_per_ray = true;
    Result<AuditResult> a = audit->Run(r.order, rays);
    ASSERT_TRUE(a.ok()) << a.message();
    EXPECT_GT(a->rays_hit, 0u);
    EXPECT_EQ(a->violating_rays, 0u);
    // The same order without the culled cells: the audit counts every cell a ray meets
    // but the order lacks, so none of the culled cells may be met.
    std::vector<uint32_t> visible_only;
    for (uint32_t t : r.order)
      if (visible[t]) visible_only.push_back(t);
    Result<AuditResult> without = audit->Run(visible_only, AuditRays::ForCamera(cam));
    ASSERT_TRUE(without.ok()) << without.message();
    EXPECT_EQ(without->missing_cells, 0u);
    EXPECT_EQ(without->violating_rays, 0u);
  }
}

// The block boxes mark whole runs of cells outside the frustum (0), or clearly inside it (2),
// without reading them, and give exactly the per-cell values: on a generated mesh (blocks spread across the grid), a
// graded one, from inside and outside, along the
// diagonal and with eyes on the mesh's faces.
TEST(Frustum, BlockBoundsGiveThePerCellValues) {
  for (const char* spec : {"builtin:cheese,cells=20000", "builtin:graded,cells=20000"}) {
    Result<TetMesh> mesh = LoadMesh(spec);
    ASSERT_TRUE(mesh.ok()) << mesh.message();
    const TetBlockBounds blocks = MakeTetBlockBounds(mesh.value());
    ASSERT_EQ(blocks.lo.size(), 3 * size_t((mesh->num_tets() + 63) / 64));
    const BoundingBox box = VertexBounds(mesh.value());
    const Vec3 mid = Scale(Add(box.lo, box.hi), 0.5), d = Sub(box.hi, box.lo);
    uint64_t culled_by_blocks = 0, inside_blocks = 0;
    for (int i = 0; i < 24; ++i) {
      Camera cam;
      const double s = i / 23.0;
      // A path through the box, a camera turning around, and eyes on the box's faces.
      cam.eye = Add(box.lo, {d[0] * (-0.2 + 1.4 * s), d[1] * (-0.2 + 1.4 * s), d[2] * 0.4});
      if (i % 3 == 1) cam.eye = {mid[0], mid[1], box.lo[2]};
      cam.target = Add(cam.eye, {std::cos(0.7 * i), std::sin(0.7 * i), 0.3 * ((i % 5) - 2)});
      cam.fov_deg = 20 + 5 * (i % 9);
      cam.width = 64 + 8 * (i % 4);
      cam.height = 48;
      std::vector<uint8_t> plain, fast;
      const uint32_t hidden = CellsInFrustum(mesh.value(), cam, plain);
      EXPECT_EQ(CellsInFrustum(mesh.value(), cam, fast, &blocks), hidden) << spec << " " << i;
      EXPECT_EQ(fast, plain) << spec << " camera " << i;
      // Blocks wholly outside (all cells 0) and wholly inside (all 2): the cameras give
      // both block tests work to do.
      for (size_t b = 0; b * 64 < plain.size(); ++b) {
        bool out = true, in = true;
        for (size_t t = b * 64; t < std::min(plain.size(), b * 64 + 64); ++t) {
          out &= plain[t] == 0;
          in &= plain[t] == 2;
        }
        culled_by_blocks += out;
        inside_blocks += in;
      }
    }
    EXPECT_GT(culled_by_blocks, 0u) << spec;
    EXPECT_GT(inside_blocks, 0u) << spec;
  }
}

// The boundary phase skips the facets of cells CellsInFrustum found outside, without
// projecting them: the same arcs and counters as projecting every facet. Also with a view
// whose eye is not the camera's (then nothing may be skipped).
TEST(Frustum, BoundaryPhaseSkipsCellsOutsideWithTheSameArcs) {
  for (const char* spec : {"builtin:cheese,cells=20000", "builtin:islands,cells=20000"}) {
    Result<TetMesh> mesh = LoadMesh(spec);
    ASSERT_TRUE(mesh.ok()) << mesh.message();
    Result<Topology> topo = BuildTopology(mesh.value());
    ASSERT_TRUE(topo.ok());
    const BoundaryArcFinder finder(mesh.value(), topo.value());
    const BoundingBox box = VertexBounds(mesh.value());
    const Vec3 d = Sub(box.hi, box.lo);
    uint32_t skipped = 0, partial_outside = 0;
    for (int i = 0; i < 12; ++i) {
      const double s = i / 11.0;
      Camera cam;
      cam.eye = Add(box.lo, {d[0] * (-0.2 + 1.4 * s), d[1] * (-0.1 + 1.2 * s), d[2] * 0.45});
      cam.target = Add(cam.eye, {std::cos(0.9 * i), std::sin(0.9 * i), 0.2});
      cam.fov_deg = 30 + 10 * (i % 4);
      cam.width = 80;
      cam.height = 60;
      std::vector<uint8_t> visible;
      skipped += CellsInFrustum(mesh.value(), cam, visible);
      for (bool same_eye : {true, false}) {
        View view;
        view.camera = cam;
        view.eye = same_eye ? cam.eye : Add(cam.eye, {1e-3 * d[0], 0, 0});
        std::vector<int8_t> facing;
        finder.Facing(view.eye, facing);
        std::vector<std::pair<uint32_t, uint32_t>> plain, fast;
        SortStats a, b;
        finder.Find(view, facing, PairSearch::kGrid, 20, plain, a);
        finder.Find(view, facing, PairSearch::kGrid, 20, fast, b, SortParams{}.box_limit, &visible);
        EXPECT_EQ(fast, plain) << spec << " camera " << i;
        EXPECT_EQ(b.facet_pairs_tested, a.facet_pairs_tested);
        EXPECT_EQ(b.skipped_facets, a.skipped_facets);
        EXPECT_EQ(b.boxes, a.boxes);
        if (!same_eye) continue;
        // A Facing told the visibility leaves the facets of cells outside unevaluated
        // (kFacingOutside), the others as they were, and Find gives the same arcs; its
        // skipped count now also has the facets of cells outside that are edge-on.
        std::vector<int8_t> partial;
        finder.Facing(view.eye, partial, &visible);
        ASSERT_EQ(partial.size(), facing.size());
        uint32_t outside = 0, edge_on_outside = 0;
        for (size_t f = 0; f < facing.size(); ++f) {
          if (partial[f] == BoundaryArcFinder::kFacingOutside) {
            ++outside;
            edge_on_outside += facing[f] == 0;
          } else {
            EXPECT_EQ(partial[f], facing[f]) << spec << " camera " << i << " facet " << f;
          }
        }
        std::vector<std::pair<uint32_t, uint32_t>> lean;
        SortStats c;
        finder.Find(view, partial, PairSearch::kGrid, 20, lean, c, SortParams{}.box_limit,
                    &visible);
        EXPECT_EQ(lean, plain) << spec << " camera " << i;
        EXPECT_EQ(c.facet_pairs_tested, a.facet_pairs_tested);
        EXPECT_EQ(c.skipped_facets, a.skipped_facets + edge_on_outside);
        EXPECT_EQ(c.boxes, a.boxes);
        partial_outside += outside;
      }
    }
    EXPECT_GT(skipped, 0u) << spec;
    EXPECT_GT(partial_outside, 0u) << spec;
  }
}

}  // namespace
}  // namespace xmpvo

namespace xmpvo {
namespace {

// Cameras no ray can be made for are refused, never turned into NaN frames.
TEST(CameraFrame, RefusesUnusableCameras) {
  CameraFrame f;
  Camera ok;
  ok.eye = {0, 0, 5};
  ok.target = {0, 1, 0};
  EXPECT_TRUE(MakeCameraFrame(ok, f));
  for (const Vec3& up : {Vec3{0, 0, 0}, Vec3{0, 1, -5}, Vec3{NAN, 0, 1}}) {
    Camera c = ok;
    c.up = up;
    EXPECT_FALSE(MakeCameraFrame(c, f)) << up[0] << "," << up[1] << "," << up[2];
  }
  Camera same = ok;
  same.target = same.eye;
  EXPECT_FALSE(MakeCameraFrame(same, f));
  Camera wide = ok;
  wide.fov_deg = 180;
  EXPECT_FALSE(MakeCameraFrame(wide, f));
}

}  // namespace
}  // namespace xmpvo
