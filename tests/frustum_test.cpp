// SPDX-License-Identifier: Apache-2.0
// Cells outside a camera's frustum are not modelled, and never wrongly so.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/audit/order_audit.h"
#include "engine/io/mesh_io.h"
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
