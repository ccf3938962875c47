// SPDX-License-Identifier: Apache-2.0
// The facade (xmpvo/xmpvo.h) gives what the parts give: an exact order that passes the
// audit, a render equal to the reference within kSplatTolerance, input-index round trips,
// errors instead of aborts, and a job run in this process.
#include "xmpvo/xmpvo.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "render/splat_renderer.h"
#include "test_folder.h"

namespace xmpvo {
namespace {

TEST(Facade, SortAuditRender) {
  EXPECT_STREQ(LibraryVersion(), XMPVO_VERSION_STRING);
  Result<Volume> v = Volume::Load("builtin:cheese,cells=2000");
  ASSERT_TRUE(v.ok()) << v.message();
  CameraFraming f;
  f.width = 48, f.height = 32;
  const Camera cam = v->Frame(f).value();
  View view;
  view.eye = cam.eye;
  view.camera = cam;
  Result<SortResult> sorted = v->Sort(view);
  ASSERT_TRUE(sorted.ok()) << sorted.message();
  Result<AuditResult> audit = v->Audit(sorted->order, AuditRays::ForCamera(cam));
  ASSERT_TRUE(audit.ok()) << audit.message();
  EXPECT_GT(audit->rays_hit, 0u);
  EXPECT_EQ(audit->violating_rays, 0u);

  RenderOptions o;
  Result<Image> splat = v->Render(cam, o);
  o.reference = true;
  Result<Image> ref = v->Render(cam, o);
  ASSERT_TRUE(splat.ok() && ref.ok());
  double max_diff = 0, max_alpha = 0;
  for (size_t i = 0; i < splat->rgba.size(); ++i) {
    max_diff = std::max(max_diff, double(std::abs(splat->rgba[i] - ref->rgba[i])));
    if (i % 4 == 3) max_alpha = std::max(max_alpha, double(splat->rgba[i]));
  }
  EXPECT_LE(max_diff, kSplatTolerance);
  EXPECT_GT(max_alpha, 0.01);

  const std::vector<uint32_t> cells = v->InputCells(sorted->order);
  Result<std::vector<uint32_t>> back = v->TetsOfInputCells(cells);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back.value(), sorted->order);
  std::vector<uint32_t> twice = {cells[0], cells[0]};
  Result<std::vector<uint32_t>> dup = v->TetsOfInputCells(twice);
  ASSERT_FALSE(dup.ok());
  EXPECT_NE(dup.message().find("listed twice"), std::string::npos);
}

TEST(Facade, ErrorsNotAborts) {
  EXPECT_FALSE(Volume::Load("/nonexistent/mesh.vtk").ok());
  Volume v = Volume::Load("builtin:cheese,cells=2000").value();
  View view;
  Camera bad;
  bad.eye = bad.target = {1, 1, 1};
  view.camera = bad;
  EXPECT_FALSE(v.Sort(view).ok());
  SortParams p;
  p.grid = 0;
  EXPECT_FALSE(v.Sort(View{}, p).ok());
  RenderOptions o;
  o.field = "nope";
  Result<Image> img = v.Render(v.Frame({}).value(), o);
  ASSERT_FALSE(img.ok());
  EXPECT_NE(img.message().find("nope"), std::string::npos);
  EXPECT_FALSE(RunJob("/nonexistent/job.json").ok());
  // An eye outside the exact predicates' domain is an error, as --eye is in the CLI.
  View far;
  far.eye = {1e300, 0, 0};
  Result<SortResult> s = v.Sort(far);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("eye x = 1e+300 exceeds 2^250"), std::string::npos) << s.message();
  far.eye = {0.5, 1e-300, 0.5};
  EXPECT_FALSE(v.Sort(far).ok());
  CameraFraming tiny_zoom;
  tiny_zoom.zoom = 1e-200;
  EXPECT_FALSE(v.Frame(tiny_zoom).ok());
}

TEST(Facade, RunJob) {
  const std::string dir = test::Folder("facade_job");
  const std::string job = dir + "/job.json";
  std::ofstream(job) << R"({"mesh": "builtin:cheese,cells=2000",
    "camera": {"orbit": {"radius": 120}, "frames": 2}, "render": {"size": [16, 12]},
    "output": {"folder": ")"
                     << dir << R"(/out"}})";
  Result<JobOutcome> r = RunJob(job);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->exit_status, 0);
  EXPECT_EQ(r->frames_ok, 2u);
  EXPECT_TRUE(std::filesystem::exists(r->manifest_path));
}

}  // namespace
}  // namespace xmpvo
