// SPDX-License-Identifier: Apache-2.0
// The splat compositor against the reference ray caster: with an exact order (xmpvo) the
// images agree within kSplatTolerance on builtin box, cheese and rings and on spx and
// t5_voids_50k, seen from outside, from inside a cell and from a cavity; with the
// approximate centroid order on cheese they clearly do not. Also: the same bits for 1 and
// 2 threads, partial orders, and errors.
#include "render/splat_renderer.h"

#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "render/reference_renderer.h"
#include "render_test_util.h"

namespace xmpvo {
namespace {

using test::BitIdentical;
using test::GetRenderScene;
using test::RenderScene;

// The same frame rendered with 1 and with 2 worker threads.
struct OneAndTwoThreads {
  Image one, two;
  RenderStats st1, st2;
};
OneAndTwoThreads RenderOnOneAndTwoThreads(const RenderScene& s, const std::vector<uint32_t>& order,
                                          const RenderSettings& set) {
  OneAndTwoThreads r;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    r.one = RenderSplat(s.mesh, order, set, &r.st1).value();
  }
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    r.two = RenderSplat(s.mesh, order, set, &r.st2).value();
  }
  return r;
}

// Splat versus reference for one camera; returns the max abs difference per channel.
double SplatVersusReference(const RenderScene& s, const Camera& cam, SortMethod method,
                            RenderStats* splat_stats = nullptr) {
  Result<ReferenceRenderer> ref = ReferenceRenderer::Create(s.mesh);
  EXPECT_TRUE(ref.ok()) << ref.message();
  if (!ref.ok()) return 1e9;
  RenderStats rs, ss;
  Result<Image> a = ref->Render(s.Settings(cam), &rs);
  Result<Image> b = RenderSplat(s.mesh, s.Order(cam, method), s.Settings(cam), &ss);
  EXPECT_TRUE(a.ok()) << a.message();
  EXPECT_TRUE(b.ok()) << b.message();
  if (!a.ok() || !b.ok()) return 1e9;
  EXPECT_GT(ss.covered_pixels, ss.pixels / 20) << s.spec;  // the view sees the mesh
  EXPECT_GE(ss.cell_fragments, ss.covered_pixels);
  // The same segments are found, but for the rare one the float face test misses.
  // (Without early termination: it skips fragments behind nearly opaque pixels.)
  if (ss.terminated_pixels == 0)
    EXPECT_NEAR(double(rs.cell_fragments), double(ss.cell_fragments),
                1e-3 * double(ss.cell_fragments));
  else
    EXPECT_LT(double(ss.cell_fragments), (1 + 1e-3) * double(rs.cell_fragments));
  if (splat_stats) *splat_stats = ss;
  return test::Diff(a.value(), b.value(), kSplatTolerance).max_abs;
}

struct MeshCase {
  const char* spec;
  bool has_cavity;  // a point of the bounding box near the centre is in no cell
};

class SplatMatchesReference : public testing::TestWithParam<MeshCase> {};

TEST_P(SplatMatchesReference, OutsideInsideAndCavity) {
  const std::string spec = GetParam().spec;
  const RenderScene& s =
      GetRenderScene(spec.rfind("builtin:", 0) == 0 ? spec : test::SharedMesh(spec));
  const double outside = SplatVersusReference(s, test::OutsideCamera(s), SortMethod::kXmpvo);
  EXPECT_LE(outside, kSplatTolerance) << spec << " outside";
  Vec3 eye;
  ASSERT_TRUE(test::FindEye(s, true, &eye)) << "no eye inside a cell of " << spec;
  const double in_cell = SplatVersusReference(s, test::InsideCamera(s, eye), SortMethod::kXmpvo);
  EXPECT_LE(in_cell, kSplatTolerance) << spec << " eye in a cell";
  double in_void = 0;
  if (GetParam().has_cavity) {
    ASSERT_TRUE(test::FindEye(s, false, &eye)) << "no eye in a void of " << spec;
    in_void = SplatVersusReference(s, test::InsideCamera(s, eye), SortMethod::kXmpvo);
    EXPECT_LE(in_void, kSplatTolerance) << spec << " eye in a void";
  }
  std::printf(
      "[ info ] %s: max abs difference splat vs reference: outside %.3g, in a cell %.3g, "
      "in a void %.3g\n",
      spec.c_str(), outside, in_cell, in_void);
}

INSTANTIATE_TEST_SUITE_P(Meshes, SplatMatchesReference,
                         testing::Values(MeshCase{"builtin:box,cells=20000", false},
                                         MeshCase{"builtin:cheese,cells=20000", true},
                                         MeshCase{"builtin:rings,cells=20000", true},
                                         MeshCase{"spx.vtk", true},
                                         MeshCase{"t5_voids_50k.msh", true}),
                         [](const testing::TestParamInfo<MeshCase>& p) {
                           std::string n = p.param.spec;
                           n = n.substr(0, n.find_first_of(",."));
                           if (n.rfind("builtin:", 0) == 0) n = n.substr(8);
                           return n;
                         });

// Eyes on a vertex, an edge and a face of the box's grid (integer coordinates): many cells
// contain the eye, their segments start at t = 0, and their footprints are unbounded.
TEST(SplatRenderer, EyeOnVertexEdgeAndFace) {
  const RenderScene& s = GetRenderScene("builtin:box,cells=20000");
  const Vec3 v = {std::round(s.centre[0]), std::round(s.centre[1]), std::round(s.centre[2])};
  for (const Vec3& eye : {v, Add(v, {0.5, 0, 0}), Add(v, {0.3, 0.6, 0})}) {
    ASSERT_GE(LocatePoint(s.mesh, eye).size(), 2u);
    const double d =
        SplatVersusReference(s, test::InsideCamera(s, eye, 96, 64), SortMethod::kXmpvo);
    EXPECT_LE(d, kSplatTolerance) << eye[0] << "," << eye[1] << "," << eye[2];
  }
}

// Issue #14's integer eyes on the box: rays lying in faces shared by two cells (the
// diagonal pixels of a square image lie exactly in the Kuhn grid's planes through the eye)
// were counted by both cells, a dotted bright line 0.2 off. Each stretch belongs to one
// cell now, in the splat and (by its own code) in the reference; translucent and opaque.
TEST(SplatRenderer, RaysInSharedFacesCountOnce) {
  struct Case {
    const char* spec;
    Vec3 eye, target, up;
  };
  const Case cases[] = {{"builtin:box,cells=10000", {-40, 11, 10}, {11, 11, 10}, {0, 0, 1}},
                        {"builtin:box,cells=2000", {2.5, 2.5, -10}, {2.5, 2.5, 6.5}, {0, 1, 0}},
                        {"builtin:box,cells=2000", {3, 3, 3}, {7, 6, 4}, {0, 0, 1}}};
  for (const Case& c : cases) {
    const RenderScene& s = GetRenderScene(c.spec);
    Camera cam = test::MakeCamera(c.eye, c.target, 64, 64, 45);
    cam.up = c.up;
    Result<ReferenceRenderer> ref = ReferenceRenderer::Create(s.mesh);
    ASSERT_TRUE(ref.ok());
    for (float scale : {0.2f, 1.0f, 3.0f}) {  // translucent to opaque
      TransferFunctionSpec spec = test::TestTransferFunction();
      for (TfPoint& p : spec.points) p.rgba[3] = std::min(0.999f, p.rgba[3] * scale);
      const TransferFunction tf =
          TransferFunction::Create(spec, s.scalar.lo, s.scalar.hi, s.diagonal).value();
      RenderSettings rs = s.Settings(cam);
      rs.transfer = &tf;
      const Image a = ref->Render(rs, nullptr).value();
      const Image b = RenderSplat(s.mesh, s.Order(cam), rs, nullptr).value();
      const double d = test::Diff(a, b, kSplatTolerance).max_abs;
      std::printf("[ info ] %s eye %g,%g,%g opacity x%g: splat vs reference %.3g\n", c.spec,
                  c.eye[0], c.eye[1], c.eye[2], scale, d);
      EXPECT_LE(d, kSplatTolerance) << c.spec << " eye " << c.eye[0] << "," << c.eye[1] << ","
                                    << c.eye[2] << " opacity x" << scale;
    }
  }
}

TEST(SplatRenderer, CentroidOrderIsVisiblyWrongOnCheese) {
  const RenderScene& s = GetRenderScene("builtin:cheese,cells=20000");
  const Camera cam = test::OutsideCamera(s);
  const double exact = SplatVersusReference(s, cam, SortMethod::kXmpvo);
  const double centroid = SplatVersusReference(s, cam, SortMethod::kCentroid);
  std::printf("[ info ] cheese: max abs difference xmpvo %.3g, centroid %.3g\n", exact, centroid);
  EXPECT_LE(exact, kSplatTolerance);
  EXPECT_GT(centroid, 100 * kSplatTolerance);
}

TEST(SplatRenderer, SameBitsForOneAndTwoThreads) {
  const RenderScene& s = GetRenderScene("builtin:cheese,cells=20000");
  Vec3 eye;
  ASSERT_TRUE(test::FindEye(s, false, &eye));
  // Sizes that are not multiples of the tile size; an eye in a cavity, so cells cross the
  // eye's plane and cover many tiles.
  for (const Camera& cam : {test::OutsideCamera(s, 150, 97), test::InsideCamera(s, eye, 150, 97)}) {
    const std::vector<uint32_t> order = s.Order(cam);
    const auto [one, two, st1, st2] = RenderOnOneAndTwoThreads(s, order, s.Settings(cam));
    EXPECT_TRUE(BitIdentical(one, two));
    EXPECT_EQ(st1.cell_fragments, st2.cell_fragments);
    EXPECT_EQ(st1.covered_pixels, st2.covered_pixels);
    EXPECT_EQ(st1.pixels, 150u * 97u);
  }
}

// Two kinds of transfer function the kernel treats apart: a two-point ramp (every cell in
// one linear piece: its segments are integrated and composited with lane = pixel) and
// narrow peaks over zero opacity (most segment parts lie in zero-opacity pieces and are not
// integrated). Both agree with the reference from outside and from a cavity, with the same
// bits and counters for 1 and 2 threads.
TEST(SplatRenderer, OnePieceAndZeroOpacityPieces) {
  const RenderScene& s = GetRenderScene("builtin:cheese,cells=20000");
  TransferFunctionSpec ramp = test::TestTransferFunction();
  ramp.points = {{0.0, {0.0f, 0.2f, 1.0f, 0.05f}}, {1.0, {1.0f, 0.4f, 0.0f, 0.4f}}};
  TransferFunctionSpec peaks = test::TestTransferFunction();
  peaks.points = {{0.0, {0.0f, 0.2f, 1.0f, 0.0f}},  {0.27, {0.0f, 0.5f, 1.0f, 0.0f}},
                  {0.3, {0.2f, 1.0f, 0.5f, 0.8f}},  {0.33, {0.4f, 1.0f, 0.2f, 0.0f}},
                  {0.67, {0.9f, 0.6f, 0.1f, 0.0f}}, {0.7, {1.0f, 0.3f, 0.0f, 0.9f}},
                  {0.73, {1.0f, 0.1f, 0.0f, 0.0f}}, {1.0, {0.5f, 0.0f, 0.0f, 0.0f}}};
  Vec3 eye;
  ASSERT_TRUE(test::FindEye(s, false, &eye));
  for (const TransferFunctionSpec* spec : {&ramp, &peaks}) {
    const TransferFunction tf =
        TransferFunction::Create(*spec, s.scalar.lo, s.scalar.hi, s.diagonal).value();
    for (const Camera& cam :
         {test::OutsideCamera(s, 150, 97), test::InsideCamera(s, eye, 150, 97)}) {
      const std::vector<uint32_t> order = s.Order(cam);
      RenderSettings set = s.Settings(cam);
      set.transfer = &tf;
      Result<ReferenceRenderer> ref = ReferenceRenderer::Create(s.mesh);
      ASSERT_TRUE(ref.ok()) << ref.message();
      RenderStats rs;
      const Image want = ref->Render(set, &rs).value();
      const auto [one, two, st1, st2] = RenderOnOneAndTwoThreads(s, order, set);
      EXPECT_TRUE(BitIdentical(one, two));
      EXPECT_EQ(st1.cell_fragments, st2.cell_fragments);
      EXPECT_EQ(st1.covered_pixels, st2.covered_pixels);
      EXPECT_EQ(st1.terminated_pixels, st2.terminated_pixels);
      EXPECT_GT(st1.covered_pixels, st1.pixels / 20);
      const double d = test::Diff(want, one, kSplatTolerance).max_abs;
      EXPECT_LE(d, kSplatTolerance) << (spec == &ramp ? "ramp" : "peaks");
      std::printf("[ info ] %s: max abs difference splat vs reference %.3g\n",
                  spec == &ramp ? "one piece" : "zero-opacity pieces", d);
    }
  }
}

// Early termination (front to back): against the same order composited to the end
// (min_transmittance 0), every channel within the bound; counters zero without it and
// non-zero with an opaque transfer function; the same bits and counters for 1 and 2 threads.
TEST(SplatRenderer, TerminationStaysWithinItsBound) {
  const RenderScene& s = GetRenderScene("builtin:cheese,cells=20000");
  TransferFunctionSpec opaque = test::TestTransferFunction();
  for (TfPoint& p : opaque.points) p.rgba[3] = std::max(p.rgba[3], 0.9f);
  const TransferFunction tf =
      TransferFunction::Create(opaque, s.scalar.lo, s.scalar.hi, s.diagonal).value();
  const Camera cam = test::OutsideCamera(s, 150, 97);
  const std::vector<uint32_t> order = s.Order(cam);
  RenderSettings full = s.Settings(cam);
  full.transfer = &tf;
  full.min_transmittance = 0;
  RenderStats sf;
  const Image ref = RenderSplat(s.mesh, order, full, &sf).value();
  EXPECT_EQ(sf.terminated_pixels, 0u);
  EXPECT_EQ(sf.skipped_fragments, 0u);
  for (double bound : {1e-5, 1e-3, 0.05}) {
    RenderSettings cut = full;
    cut.min_transmittance = bound;
    const auto [one, two, st1, st2] = RenderOnOneAndTwoThreads(s, order, cut);
    EXPECT_TRUE(BitIdentical(one, two));
    EXPECT_EQ(st1.terminated_pixels, st2.terminated_pixels);
    EXPECT_EQ(st1.skipped_fragments, st2.skipped_fragments);
    EXPECT_GT(st1.terminated_pixels, sf.covered_pixels / 4) << bound;
    EXPECT_LE(st1.terminated_pixels, sf.covered_pixels);
    EXPECT_GT(st1.skipped_fragments, 0u);
    EXPECT_LT(st1.cell_fragments, sf.cell_fragments);
    // Every fragment is either composited or skipped (candidates the clip would reject are
    // counted as skipped too, so the sum is at least the full count).
    EXPECT_GE(st1.cell_fragments + st1.skipped_fragments, sf.cell_fragments);
    const double diff = test::Diff(ref, one, bound).max_abs;
    // The bound, plus float rounding of the compositing (same fragments, same order).
    EXPECT_LE(diff, bound + 1e-6) << bound;
    std::printf(
        "[ info ] min_transmittance %g: max difference %.3g, %llu pixels terminated, "
        "%llu candidates skipped (%llu fragments without termination)\n",
        bound, diff, (unsigned long long)st1.terminated_pixels,
        (unsigned long long)st1.skipped_fragments, (unsigned long long)sf.cell_fragments);
  }
}

// Cells whose scalar range has zero opacity are skipped at binning (counted), and the image
// is the one of compositing them (they add nothing): same within float rounding.
TEST(SplatRenderer, EmptyCellsAreSkipped) {
  const RenderScene& s = GetRenderScene("builtin:cheese,cells=20000");
  TransferFunctionSpec holes = test::TestTransferFunction();
  // Zero opacity over the lower half of the range.
  holes.points = {{0.0, {0.0f, 0.1f, 1.0f, 0.0f}},
                  {0.5, {0.0f, 1.0f, 0.3f, 0.0f}},
                  {0.7, {1.0f, 1.0f, 0.0f, 0.3f}},
                  {1.0, {1.0f, 0.0f, 0.0f, 0.6f}}};
  const TransferFunction tf =
      TransferFunction::Create(holes, s.scalar.lo, s.scalar.hi, s.diagonal).value();
  const Camera cam = test::OutsideCamera(s, 150, 97);
  const std::vector<uint32_t> order = s.Order(cam);
  RenderSettings set = s.Settings(cam);
  set.transfer = &tf;
  set.min_transmittance = 0;
  RenderStats st, st_default;
  const Image img = RenderSplat(s.mesh, order, set, &st).value();
  EXPECT_GT(st.empty_cells, order.size() / 10);
  EXPECT_LT(st.empty_cells, order.size());
  // The test scene's own function has no zero opacity: no cell is empty.
  ASSERT_TRUE(RenderSplat(s.mesh, order, s.Settings(cam), &st_default).ok());
  EXPECT_EQ(st_default.empty_cells, 0u);
  // Against the same function with a faint opacity (1e-7) instead of 0 there: no cell is
  // empty, every one is integrated, and the image differs by the faint part only.
  TransferFunctionSpec faint = holes;
  faint.points[0].rgba[3] = faint.points[1].rgba[3] = 1e-7f;
  const TransferFunction tf_faint =
      TransferFunction::Create(faint, s.scalar.lo, s.scalar.hi, s.diagonal).value();
  RenderSettings all = set;
  all.transfer = &tf_faint;
  RenderStats sa;
  const Image want = RenderSplat(s.mesh, order, all, &sa).value();
  EXPECT_EQ(sa.empty_cells, 0u);
  EXPECT_GT(sa.cell_fragments, st.cell_fragments);
  EXPECT_LE(test::Diff(want, img, 1e-5).max_abs, 1e-5);
}

// Cell data (ScalarSource::per_tet): one value per tet, constant in it; the splat agrees
// with the per-vertex field whose vertices all carry that tet's value (a mesh of one tet)
// and renders every tet with its own value.
TEST(SplatRenderer, PerTetScalars) {
  const RenderScene& s = GetRenderScene("builtin:cheese,cells=5000");
  ScalarSource cells;
  cells.name = "cells";
  cells.per_tet = true;
  cells.values.resize(s.mesh.num_tets());
  for (uint32_t t = 0; t < s.mesh.num_tets(); ++t) {
    const uint32_t* v = s.mesh.tet(t);
    cells.values[t] = (s.scalar.values[v[0]] + s.scalar.values[v[1]] + s.scalar.values[v[2]] +
                       s.scalar.values[v[3]]) /
                      4;
  }
  cells.lo = *std::min_element(cells.values.begin(), cells.values.end());
  cells.hi = *std::max_element(cells.values.begin(), cells.values.end());
  const Camera cam = test::OutsideCamera(s, 96, 64);
  const std::vector<uint32_t> order = s.Order(cam);
  RenderSettings set = s.Settings(cam);
  set.scalar = &cells;
  set.min_transmittance = 0;  // the same fragments for both fields
  RenderStats st;
  Result<Image> img = RenderSplat(s.mesh, order, set, &st);
  ASSERT_TRUE(img.ok()) << img.message();
  EXPECT_GT(st.cell_fragments, 0u);
  // The per-vertex field varies inside the tets: another image from the same segments.
  RenderStats sv;
  RenderSettings per_vertex = s.Settings(cam);
  per_vertex.min_transmittance = 0;
  const Image vertex = RenderSplat(s.mesh, order, per_vertex, &sv).value();
  EXPECT_EQ(sv.cell_fragments, st.cell_fragments);  // same segments
  EXPECT_FALSE(BitIdentical(vertex, img.value()));
  // A constant: the per-tet field and the per-vertex one with the same value give the same
  // bits.
  ScalarSource flat_tets = cells, flat_vertices = s.scalar;
  std::fill(flat_tets.values.begin(), flat_tets.values.end(), 0.7f * cells.hi);
  std::fill(flat_vertices.values.begin(), flat_vertices.values.end(), 0.7f * cells.hi);
  RenderSettings a = set, b = set;
  a.scalar = &flat_tets;
  b.scalar = &flat_vertices;
  EXPECT_TRUE(BitIdentical(RenderSplat(s.mesh, order, a, nullptr).value(),
                           RenderSplat(s.mesh, order, b, nullptr).value()));
  // Wrong size: an error naming tets.
  cells.values.pop_back();
  Result<Image> bad = RenderSplat(s.mesh, order, set, nullptr);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("tets"), std::string::npos) << bad.message();
}

TEST(SplatRenderer, PartialOrderDrawsOnlyItsCells) {
  const RenderScene& s = GetRenderScene("builtin:cheese,cells=20000");
  const Camera cam = test::OutsideCamera(s, 64, 48);
  std::vector<uint32_t> order = s.Order(cam);
  RenderStats all, half, none;
  const Image full = RenderSplat(s.mesh, order, s.Settings(cam), &all).value();
  order.resize(order.size() / 2);
  ASSERT_TRUE(RenderSplat(s.mesh, order, s.Settings(cam), &half).ok());
  EXPECT_LT(half.cell_fragments, all.cell_fragments);
  EXPECT_GT(half.cell_fragments, 0u);
  const Image empty = RenderSplat(s.mesh, {}, s.Settings(cam), &none).value();
  EXPECT_EQ(none.cell_fragments, 0u);
  EXPECT_EQ(none.covered_pixels, 0u);
  // Nothing but the background.
  for (uint32_t y = 0; y < cam.height; ++y)
    for (uint32_t x = 0; x < cam.width; ++x)
      for (int c = 0; c < 4; ++c) ASSERT_EQ(empty.pixel(x, y)[c], s.Settings(cam).background[c]);
  EXPECT_FALSE(BitIdentical(full, empty));
}

TEST(SplatRenderer, BadOrderAndBadCameraAreErrors) {
  const RenderScene& s = GetRenderScene("builtin:cheese,cells=5000");
  const Camera cam = test::OutsideCamera(s, 32, 24);
  const uint32_t nt = s.mesh.num_tets();
  Result<Image> out = RenderSplat(s.mesh, {0, 1, nt}, s.Settings(cam), nullptr);
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.message().find("order entry 2"), std::string::npos) << out.message();
  Result<Image> twice = RenderSplat(s.mesh, {5, 3, 5}, s.Settings(cam), nullptr);
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.message().find("tet 5"), std::string::npos) << twice.message();
  EXPECT_NE(twice.message().find("twice"), std::string::npos) << twice.message();

  Camera bad = cam;
  bad.up = {0, 0, 0};
  Result<Image> no_up = RenderSplat(s.mesh, {0}, s.Settings(bad), nullptr);
  ASSERT_FALSE(no_up.ok());
  EXPECT_NE(no_up.message().find("unusable camera"), std::string::npos);
  bad = cam;
  bad.fov_deg = 180;
  EXPECT_FALSE(RenderSplat(s.mesh, {0}, s.Settings(bad), nullptr).ok());
  bad = cam;
  bad.width = 0;
  EXPECT_FALSE(RenderSplat(s.mesh, {0}, s.Settings(bad), nullptr).ok());
  bad = cam;
  bad.width = 70000;
  EXPECT_FALSE(RenderSplat(s.mesh, {0}, s.Settings(bad), nullptr).ok());
  RenderSettings no_scalar = s.Settings(cam);
  no_scalar.scalar = nullptr;
  EXPECT_FALSE(RenderSplat(s.mesh, {0}, no_scalar, nullptr).ok());
}

}  // namespace
}  // namespace xmpvo
