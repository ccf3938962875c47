// SPDX-License-Identifier: Apache-2.0
// The reference ray caster, and the hand-computed cases for both renderers: one
// tetrahedron of constant scalar, whose pixels must equal the analytic emission-absorption
// value of the chord, computed here independently (ray-triangle intersections of its four
// faces, not the renderers' plane clip); the box as a constant medium (1 - exp(-sigma L),
// L the chord of the box by the slab test) and as a linear colour ramp (its closed form),
// from eyes outside, inside, on the axis and on the grid's planes, on square images whose
// diagonal rays lie exactly in the Kuhn cells' shared faces. Also: thread-count
// independence, concurrent renders from different eyes, and errors.
#include "render/reference_renderer.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <thread>
#include <vector>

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

// The box as a medium whose colour is linear in x and opacity constant. With ramp = false
// the colour is constant too. Every pixel has a closed form along the chord of the box.
void CheckBoxMedium(const Camera& cam, bool ramp,
                    const char* spec_name = "builtin:box,cells=2000") {
  const test::RenderScene& s = GetRenderScene(spec_name);
  Result<ScalarSource> x = ResolveScalar(s.mesh, "x");
  ASSERT_TRUE(x.ok()) << x.message();
  const double x0 = s.lo[0], x1 = s.hi[0], a = 0.3, unit = 1.5;
  const float c0[3] = {0.1f, 0.9f, 0.2f}, c1[3] = {0.9f, 0.1f, 0.6f};
  TransferFunctionSpec spec;
  spec.absolute = true;
  spec.unit_length = unit;
  spec.points = {
      {x0, {c0[0], c0[1], c0[2], float(a)}},
      {x1, {ramp ? c1[0] : c0[0], ramp ? c1[1] : c0[1], ramp ? c1[2] : c0[2], float(a)}}};
  const TransferFunction tf = TransferFunction::Create(spec, x0, x1, s.diagonal).value();
  const double sigma = -std::log(1 - double(float(a))) / unit;
  RenderSettings rs;
  rs.camera = cam;
  rs.scalar = &x.value();
  rs.transfer = &tf;
  rs.background = {0.2f, 0.1f, 0.3f, 1.0f};
  Result<ReferenceRenderer> ref = ReferenceRenderer::Create(s.mesh);
  ASSERT_TRUE(ref.ok()) << ref.message();
  const Image r = ref->Render(rs, nullptr).value();
  const Image sp = RenderSplat(s.mesh, s.Order(cam), rs, nullptr).value();
  CameraFrame frame;
  ASSERT_TRUE(MakeCameraFrame(cam, frame));
  double worst_ref = 0, worst_splat = 0;
  uint64_t covered = 0;
  int failures = 0;
  for (uint32_t py = 0; py < cam.height; ++py)
    for (uint32_t px = 0; px < cam.width; ++px) {
      const Vec3 d = frame.Direction(px + 0.5, py + 0.5, cam.width, cam.height);
      // Slab test; a ray in a plane of the box's boundary is ambiguous (skipped).
      double t0 = 0, t1 = std::numeric_limits<double>::infinity();
      bool skip = false;
      for (int k = 0; k < 3; ++k) {
        if (d[k] == 0) {
          skip = skip || cam.eye[k] == s.lo[k] || cam.eye[k] == s.hi[k];
          if (cam.eye[k] < s.lo[k] || cam.eye[k] > s.hi[k]) t1 = -1;
          continue;
        }
        const double ta = (s.lo[k] - cam.eye[k]) / d[k], tb = (s.hi[k] - cam.eye[k]) / d[k];
        t0 = std::max(t0, std::min(ta, tb));
        t1 = std::min(t1, std::max(ta, tb));
      }
      if (skip) continue;
      const double n = Length(d), len = std::max(0.0, t1 - t0) * n;
      const double alpha = -std::expm1(-sigma * len), trans = 1 - alpha;
      double want[4];
      for (int c = 0; c < 3; ++c) {
        // c(l) = ce + k l along the chord, l from the entry point.
        const double slope = ramp ? (double(c1[c]) - c0[c]) / (x1 - x0) : 0.0;
        const double ce = c0[c] + slope * (cam.eye[0] + t0 * d[0] - x0);
        const double k = slope * d[0] / n;
        const double integral =
            len > 0 ? ce * alpha + k * (alpha / sigma - len * trans) : 0.0;  // int c sigma T
        want[c] = integral + trans * rs.background[c];
      }
      want[3] = alpha + trans * rs.background[3];
      covered += len > 0;
      for (int c = 0; c < 4; ++c) {
        worst_ref = std::max(worst_ref, std::abs(r.pixel(px, py)[c] - want[c]));
        worst_splat = std::max(worst_splat, std::abs(sp.pixel(px, py)[c] - want[c]));
        if (failures > 8) continue;
        failures += std::abs(r.pixel(px, py)[c] - want[c]) > 2e-5;
        failures += std::abs(sp.pixel(px, py)[c] - want[c]) > 2e-5;
        EXPECT_NEAR(r.pixel(px, py)[c], want[c], 2e-5)
            << "reference pixel " << px << "," << py << " channel " << c;
        EXPECT_NEAR(sp.pixel(px, py)[c], want[c], 2e-5)
            << "splat pixel " << px << "," << py << " channel " << c;
      }
    }
  EXPECT_GT(covered, cam.width * cam.height / 50);
  std::printf("[ info ] box %s, eye %g,%g,%g: worst error reference %.3g, splat %.3g\n",
              ramp ? "ramp" : "constant", cam.eye[0], cam.eye[1], cam.eye[2], worst_ref,
              worst_splat);
}

// Eyes with integer (or half-integer) coordinates: the diagonal pixels of a square image
// then lie exactly in the planes x_a - x_b = const of the Kuhn grid's shared faces.
std::vector<Camera> BoxCameras() {
  const test::RenderScene& s = GetRenderScene("builtin:box,cells=2000");
  const double cx = std::round(s.centre[0]), cy = std::round(s.centre[1]),
               cz = std::round(s.centre[2]);
  std::vector<Camera> cams;
  cams.push_back(MakeCamera({-40, cy + 1, cz}, {cx + 1, cy + 1, cz}, 64, 64, 30));  // outside
  Camera axis = MakeCamera({cx + 0.5, cy + 0.5, -10}, {cx + 0.5, cy + 0.5, cz}, 64, 64, 50);
  axis.up = {0, 1, 0};  // on the axis, looking along it
  cams.push_back(axis);
  cams.push_back(MakeCamera({cx, cy, cz}, {cx + 4, cy + 3, cz + 1}, 64, 64, 80));       // a vertex
  cams.push_back(MakeCamera({cx + 0.5, cy, cz}, {cx + 3.5, cy + 3, cz}, 64, 64, 70));   // plane
  cams.push_back(MakeCamera({cx + 0.25, cy + 0.5, cz + 0.75}, {0, 0, 0}, 48, 40, 90));  // a cell
  return cams;
}

TEST(BoxMedium, ConstantMatchesOneMinusExpSigmaL) {
  for (const Camera& cam : BoxCameras()) CheckBoxMedium(cam, false);
}

// Issue #14's first case at the CLI's default size: the eye on the box's boundary plane
// y = 11, rays in the plane y - z = 1 crossing the cubes' main diagonals (where the
// reference once lost the chain of cells: it walks across every face at an edge now).
TEST(BoxMedium, IssueCaseAtFullSize) {
  CheckBoxMedium(MakeCamera({-40, 11, 10}, {11, 11, 10}, 640, 360, 45), false,
                 "builtin:box,cells=10000");
}

TEST(BoxMedium, LinearColourRampMatchesItsClosedForm) {
  for (const Camera& cam : BoxCameras()) CheckBoxMedium(cam, true);
}

// A narrow opacity tent (width 2w = 0.04 in x, in the middle of a unit cube: every sample
// of the reference's first slab rules falls beside it) with zero opacity elsewhere and one
// colour: each pixel is c (1 - e^-tau) + e^-tau bg, tau = the tent's optical depth along the
// ray, in closed form. The reference once agreed with itself on 0 here.
TEST(ReferenceRenderer, NarrowOpacityPeakBetweenClearStretches) {
  const test::RenderScene& s = GetRenderScene("builtin:box,cells=2000");
  Result<ScalarSource> x = ResolveScalar(s.mesh, "x");
  ASSERT_TRUE(x.ok()) << x.message();
  const double xm = std::floor(s.centre[0]) + 0.5, w = 0.02, peak = 0.9, unit = 0.25;
  ASSERT_GT(xm - w, s.lo[0]);
  ASSERT_LT(xm + w, s.hi[0]);
  const float c[3] = {0.9f, 0.6f, 0.1f};
  TransferFunctionSpec spec;
  spec.absolute = true;
  spec.unit_length = unit;
  spec.points = {{s.lo[0], {c[0], c[1], c[2], 0.0f}},
                 {xm - w, {c[0], c[1], c[2], 0.0f}},
                 {xm, {c[0], c[1], c[2], float(peak)}},
                 {xm + w, {c[0], c[1], c[2], 0.0f}},
                 {s.hi[0], {c[0], c[1], c[2], 0.0f}}};
  const TransferFunction tf =
      TransferFunction::Create(spec, s.lo[0], s.hi[0], s.diagonal).value();
  // int over the tent of -ln(1 - a(x)) dx, a linear from 0 to k = float(peak) and back:
  // 2 w (1/k) [(1 - k) ln(1 - k) - (1 - k) + 1].
  const double k = double(float(peak));
  const double tent = 2 * w * ((1 - k) * std::log(1 - k) - (1 - k) + 1) / k;
  const Camera cam = MakeCamera({-20, s.centre[1] + 0.3, s.centre[2] + 0.2},
                                {xm, s.centre[1], s.centre[2]}, 40, 30, 20);
  RenderSettings rs;
  rs.camera = cam;
  rs.scalar = &x.value();
  rs.transfer = &tf;
  rs.background = {0.1f, 0.2f, 0.3f, 1.0f};
  Result<ReferenceRenderer> ref = ReferenceRenderer::Create(s.mesh);
  ASSERT_TRUE(ref.ok()) << ref.message();
  const Image r = ref->Render(rs, nullptr).value();
  CameraFrame frame;
  ASSERT_TRUE(MakeCameraFrame(cam, frame));
  int checked = 0;
  for (uint32_t py = 0; py < cam.height; ++py)
    for (uint32_t px = 0; px < cam.width; ++px) {
      const Vec3 d = frame.Direction(px + 0.5, py + 0.5, cam.width, cam.height);
      // Only rays that cross the whole tent inside the box (y and z in range there).
      bool inside = true;
      for (double xp : {xm - w, xm + w}) {
        const double t = (xp - cam.eye[0]) / d[0];
        for (int a = 1; a < 3; ++a) {
          const double p = cam.eye[a] + t * d[a];
          inside = inside && p > s.lo[a] + 1e-9 && p < s.hi[a] - 1e-9;
        }
      }
      if (!inside) continue;
      const double tau = tent * Length(d) / std::abs(d[0]) / unit, trans = std::exp(-tau);
      for (int ch = 0; ch < 3; ++ch)
        ASSERT_NEAR(r.pixel(px, py)[ch], c[ch] * (1 - trans) + trans * rs.background[ch], 2e-5)
            << "pixel " << px << "," << py << " channel " << ch;
      ++checked;
    }
  EXPECT_GT(checked, int(cam.width * cam.height / 4));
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
