// The reference ray caster, and the hand-computed case for both renderers: one
// tetrahedron of constant scalar, whose pixels must equal the analytic emission-absorption
// value of the chord, computed here independently (ray-triangle intersections of its four
// faces, not the renderers' plane clip). Also: thread-count independence, concurrent
// renders from different eyes, and errors.
#include "render/reference_renderer.h"

#include <cmath>
#include <thread>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "engine/geometry/predicates.h"
#include "render/splat_renderer.h"
#include "render_test_util.h"

namespace xmpvo {
namespace {

using test::BitIdentical;
using test::GetRenderScene;
using test::MakeCamera;

struct HandTet {
  TetMesh mesh;
  ScalarSource scalar;
  std::unique_ptr<TransferFunction> tf;
  static constexpr float kColour[3] = {0.9f, 0.5f, 0.2f};
  static constexpr float kOpacity = 0.4f;
  static constexpr double kUnit = 0.5;

  HandTet() {
    mesh.source = "hand-made tet";
    mesh.positions = {0.1, 0.0, 0.0, 1.2, 0.1, 0.0, 0.0, 1.0, 0.1, 0.2, 0.1, 1.1};
    mesh.tet_vertex = {0, 1, 2, 3};
    if (Orient3d(mesh.position(0), mesh.position(1), mesh.position(2), mesh.position(3)) < 0)
      std::swap(mesh.tet_vertex[2], mesh.tet_vertex[3]);
    mesh.tet_input = {0};
    mesh.input_cells = 1;
    scalar.name = "constant";
    scalar.values = {0.7f, 0.7f, 0.7f, 0.7f};
    scalar.lo = scalar.hi = 0.7;
    TransferFunctionSpec spec;
    spec.absolute = true;
    spec.points = {{0, {kColour[0], kColour[1], kColour[2], kOpacity}},
                   {1, {kColour[0], kColour[1], kColour[2], kOpacity}}};
    spec.unit_length = kUnit;
    tf = std::make_unique<TransferFunction>(TransferFunction::Create(spec, 0.7, 0.7, 1).value());
  }

  // The length of the part of the ray eye + t d, t >= 0, inside the tet, from ray-triangle
  // intersections (Moller-Trumbore) of its faces; false when the ray passes too near an
  // edge or vertex to say.
  bool Chord(const Vec3& eye, const Vec3& d, double* chord) const {
    const int faces[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
    std::vector<double> ts;
    for (const auto& f : faces) {
      Vec3 p[3];
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) p[j][k] = mesh.position(f[j])[k];
      const Vec3 e1 = Sub(p[1], p[0]), e2 = Sub(p[2], p[0]);
      const Vec3 h = Cross(d, e2);
      const double det = Dot(e1, h);
      if (std::abs(det) < 1e-12) continue;
      const Vec3 s = Sub(eye, p[0]);
      const double u = Dot(s, h) / det;
      const Vec3 q = Cross(s, e1);
      const double v = Dot(d, q) / det;
      const double t = Dot(e2, q) / det;
      const double m = 1e-6;
      if (u < -m || v < -m || u + v > 1 + m) continue;
      if (u < m || v < m || u + v > 1 - m) return false;  // too near an edge
      if (t > 1e-9) ts.push_back(t);
    }
    bool eye_inside = true;  // on the inner side of every face
    for (const auto& f : faces) {
      const double *a = mesh.position(f[0]), *b = mesh.position(f[1]), *c = mesh.position(f[2]);
      const int other = 6 - f[0] - f[1] - f[2];
      eye_inside =
          eye_inside && Orient3d(a, b, c, eye.data()) * Orient3d(a, b, c, mesh.position(other)) > 0;
    }
    if (eye_inside) {
      if (ts.size() != 1) return false;
      *chord = ts[0] * Length(d);
    } else if (ts.empty()) {
      *chord = 0;
    } else {
      if (ts.size() != 2) return false;
      *chord = std::abs(ts[1] - ts[0]) * Length(d);
    }
    return true;
  }
};

void CheckHandTet(const Camera& cam, bool expect_all_covered) {
  HandTet h;
  RenderSettings rs;
  rs.camera = cam;
  rs.scalar = &h.scalar;
  rs.transfer = h.tf.get();
  rs.background = {0.1f, 0.2f, 0.3f, 1.0f};
  Result<ReferenceRenderer> ref = ReferenceRenderer::Create(h.mesh);
  ASSERT_TRUE(ref.ok()) << ref.message();
  RenderStats ref_stats, splat_stats;
  Result<Image> a = ref->Render(rs, &ref_stats);
  Result<Image> b = RenderSplat(h.mesh, {0}, rs, &splat_stats);
  ASSERT_TRUE(a.ok()) << a.message();
  ASSERT_TRUE(b.ok()) << b.message();
  CameraFrame frame;
  ASSERT_TRUE(MakeCameraFrame(cam, frame));
  const double sigma = -std::log(1.0 - HandTet::kOpacity) / HandTet::kUnit;
  uint64_t covered = 0, checked = 0;
  for (uint32_t y = 0; y < cam.height; ++y)
    for (uint32_t x = 0; x < cam.width; ++x) {
      double chord;
      if (!h.Chord(cam.eye, frame.Direction(x + 0.5, y + 0.5, cam.width, cam.height), &chord))
        continue;
      ++checked;
      covered += chord > 0;
      const double alpha = 1 - std::exp(-sigma * chord);
      double expect[4];
      for (int c = 0; c < 3; ++c) expect[c] = alpha * HandTet::kColour[c];
      expect[3] = alpha;
      for (int c = 0; c < 4; ++c) {
        const double want = expect[c] + (1 - alpha) * rs.background[c];
        EXPECT_NEAR(a->pixel(x, y)[c], want, 2e-6) << "reference pixel " << x << "," << y;
        EXPECT_NEAR(b->pixel(x, y)[c], want, 2e-6) << "splat pixel " << x << "," << y;
      }
    }
  EXPECT_GT(checked, cam.width * cam.height * 9 / 10);
  EXPECT_GT(covered, 20u);
  if (expect_all_covered) {
    EXPECT_EQ(covered, checked);
  } else {
    EXPECT_LT(covered, checked);
  }
  EXPECT_EQ(ref_stats.pixels, uint64_t(cam.width) * cam.height);
  EXPECT_EQ(splat_stats.pixels, ref_stats.pixels);
  EXPECT_EQ(splat_stats.cell_fragments, splat_stats.covered_pixels);  // one cell
  const double unchecked = double(cam.width * cam.height - checked);
  EXPECT_NEAR(double(splat_stats.covered_pixels), double(covered), unchecked);
  EXPECT_NEAR(double(ref_stats.covered_pixels), double(covered), unchecked);
}

TEST(HandComputedTet, ViewFromOutsideMatchesAnalytic) {
  CheckHandTet(MakeCamera({2.2, -1.4, 1.6}, {0.35, 0.3, 0.3}, 40, 30, 45), false);
}

TEST(HandComputedTet, ViewFromInsideMatchesAnalytic) {
  CheckHandTet(MakeCamera({0.35, 0.3, 0.3}, {2.0, 1.0, 1.5}, 40, 30, 60), true);
}

TEST(ReferenceRenderer, SameForAnyThreadCountAndConcurrentCalls) {
  const test::RenderScene& s = GetRenderScene("builtin:cheese,cells=5000");
  Result<ReferenceRenderer> ref = ReferenceRenderer::Create(s.mesh);
  ASSERT_TRUE(ref.ok()) << ref.message();
  const Camera c1 = test::OutsideCamera(s, 64, 48);
  Vec3 inside;
  ASSERT_TRUE(test::FindEye(s, true, &inside));
  const Camera c2 = test::InsideCamera(s, inside, 64, 48);
  Image one1, one2;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one1 = ref->Render(s.Settings(c1), nullptr).value();
    one2 = ref->Render(s.Settings(c2), nullptr).value();
  }
  RenderStats st;
  const Image two1 = ref->Render(s.Settings(c1), &st).value();
  EXPECT_TRUE(BitIdentical(one1, two1));
  EXPECT_GT(st.cell_fragments, st.covered_pixels);
  EXPECT_GT(st.covered_pixels, 0u);
  EXPECT_LT(st.covered_pixels, st.pixels);  // the mesh does not fill the outside view

  // Two threads rendering different eyes at once each get their own scene.
  Result<Image> r1 = Status::Error("not run"), r2 = Status::Error("not run");
  std::thread t1([&] { r1 = ref->Render(s.Settings(c1), nullptr); });
  std::thread t2([&] { r2 = ref->Render(s.Settings(c2), nullptr); });
  t1.join();
  t2.join();
  ASSERT_TRUE(r1.ok() && r2.ok());
  EXPECT_TRUE(BitIdentical(r1.value(), one1));
  EXPECT_TRUE(BitIdentical(r2.value(), one2));
}

TEST(ReferenceRenderer, Errors) {
  const test::RenderScene& s = GetRenderScene("builtin:cheese,cells=5000");
  Result<ReferenceRenderer> ref = ReferenceRenderer::Create(s.mesh);
  ASSERT_TRUE(ref.ok());
  Camera bad = test::OutsideCamera(s, 32, 24);
  bad.target = bad.eye;
  Result<Image> r = ref->Render(s.Settings(bad), nullptr);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("unusable camera"), std::string::npos) << r.message();
  Camera nan_eye = test::OutsideCamera(s, 32, 24);
  nan_eye.eye[1] = std::nan("");
  EXPECT_FALSE(ref->Render(s.Settings(nan_eye), nullptr).ok());
  RenderSettings no_tf = s.Settings(test::OutsideCamera(s, 32, 24));
  no_tf.transfer = nullptr;
  EXPECT_FALSE(ref->Render(no_tf, nullptr).ok());
  ScalarSource short_scalar = s.scalar;
  short_scalar.values.pop_back();
  RenderSettings bad_scalar = s.Settings(test::OutsideCamera(s, 32, 24));
  bad_scalar.scalar = &short_scalar;
  Result<Image> b = ref->Render(bad_scalar, nullptr);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.message().find("values"), std::string::npos) << b.message();
}

}  // namespace
}  // namespace xmpvo
