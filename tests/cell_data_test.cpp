// SPDX-License-Identifier: Apache-2.0
// Cell data (issue #16 item 5), through the public API: readers keep cell-centred fields
// (VTK CellData / CELL_DATA, AVS UCD cell data, arrays) for the volume cells; ResolveScalar
// makes them one value per tet (constant in each input cell) or averages them to the
// vertices (the plain mean of the incident input cells); both renderers honour a per-tet
// scalar. Checked: a box of two media split by a grid plane against its closed form, the
// splat against the reference on kiefer.vtu's von Mises stress and PentaHexa.vtk's cell
// scalar, the average on two hexahedra by hand, and the errors.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "engine/io/cell_arrays.h"
#include "engine/io/vtk_legacy_format.h"
#include "engine/io/vtu_format.h"
#include "engine/mesh/raw_mesh.h"
#include "render/reference_renderer.h"
#include "render/splat_renderer.h"
#include "reader_test_util.h"
#include "render_test_util.h"

namespace xmpvo {
namespace {

using test::GetRenderScene;
using test::MakeCamera;

// Renders `scalar` on the scene's mesh with both renderers (the splat with the xmpvo order).
void RenderBoth(const test::RenderScene& s, const ScalarSource& scalar, const TransferFunction& tf,
                const Camera& cam, Image* ref, Image* splat, RenderStats* splat_stats = nullptr) {
  RenderSettings rs;
  rs.camera = cam;
  rs.scalar = &scalar;
  rs.transfer = &tf;
  rs.background = {0.2f, 0.1f, 0.3f, 1.0f};
  Result<ReferenceRenderer> r = ReferenceRenderer::Create(s.mesh);
  ASSERT_TRUE(r.ok()) << r.message();
  Result<Image> a = r->Render(rs, nullptr);
  ASSERT_TRUE(a.ok()) << a.message();
  Result<Image> b = RenderSplat(s.mesh, s.Order(cam), rs, splat_stats);
  ASSERT_TRUE(b.ok()) << b.message();
  *ref = std::move(a).value();
  *splat = std::move(b).value();
}

// The box (integer Kuhn grid: every tet inside one unit cube) with a cell field that is 0
// in the cubes left of the plane x = m and 1 right of it: constant per cell, the medium is
// two slabs of constant colour and opacity, and every pixel has a closed form along its
// chord. Averaged to the vertices it would blend across the plane: this test fails then.
TEST(CellData, ConstantPerCellMatchesTwoMediaClosedForm) {
  test::RenderScene s_copy;  // the box with the cell field (RenderBoth needs mesh and topology)
  const test::RenderScene& base = GetRenderScene("builtin:box,cells=2000");
  TetMesh mesh = base.mesh;
  const double m = std::round(base.centre[0]) + 1;
  ASSERT_GT(m, base.lo[0]);
  ASSERT_LT(m, base.hi[0]);
  ScalarField medium{"medium", std::vector<float>(mesh.input_cells, 0.0f)};
  for (uint32_t t = 0; t < mesh.num_tets(); ++t) {
    double cx = 0;
    for (int k = 0; k < 4; ++k) cx += mesh.position(mesh.tet(t)[k])[0] / 4;
    medium.values[mesh.cell_of(t)] = cx > m ? 1.0f : 0.0f;
  }
  mesh.cell_fields.push_back(medium);
  Result<ScalarSource> scalar = ResolveScalar(mesh, "medium");
  ASSERT_TRUE(scalar.ok()) << scalar.message();
  ASSERT_TRUE(scalar->per_tet);
  ASSERT_TRUE(scalar->cell_data);
  ASSERT_EQ(scalar->values.size(), mesh.num_tets());
  EXPECT_EQ(scalar->lo, 0.0);
  EXPECT_EQ(scalar->hi, 1.0);

  const float ca[3] = {0.1f, 0.9f, 0.2f}, cb[3] = {0.9f, 0.1f, 0.6f};
  const double aa = 0.3, ab = 0.7, unit = 1.5;
  TransferFunctionSpec spec;
  spec.absolute = true;
  spec.unit_length = unit;
  spec.points = {{0, {ca[0], ca[1], ca[2], float(aa)}}, {1, {cb[0], cb[1], cb[2], float(ab)}}};
  const TransferFunction tf = TransferFunction::Create(spec, 0, 1, base.diagonal).value();
  const double sigma_a = -std::log(1 - double(float(aa))) / unit;
  const double sigma_b = -std::log(1 - double(float(ab))) / unit;

  s_copy.mesh = mesh;
  s_copy.topo = BuildTopology(s_copy.mesh).value();
  const Vec3 c = base.centre;
  const std::vector<Camera> cams = {
      MakeCamera({-40, c[1] + 1.3, c[2] + 0.4}, {c[0] + 1, c[1] + 1, c[2]}, 64, 48, 30),
      MakeCamera({c[0] + 35, c[1] - 20, c[2] + 9}, c, 64, 48, 35),
      MakeCamera({m - 0.37, c[1] + 0.41, c[2] + 0.29}, {m + 3, c[1] + 2, c[2] - 1}, 64, 48, 80)};
  for (const Camera& cam : cams) {
    Image ref, splat;
    RenderBoth(s_copy, scalar.value(), tf, cam, &ref, &splat);
    CameraFrame frame;
    ASSERT_TRUE(MakeCameraFrame(cam, frame));
    const float bgc[4] = {0.2f, 0.1f, 0.3f, 1.0f};  // RenderBoth's background
    double worst_ref = 0, worst_splat = 0;
    uint64_t two_media = 0;
    int failures = 0;
    for (uint32_t py = 0; py < cam.height; ++py)
      for (uint32_t px = 0; px < cam.width; ++px) {
        const Vec3 d = frame.Direction(px + 0.5, py + 0.5, cam.width, cam.height);
        double t0 = 0, t1 = std::numeric_limits<double>::infinity();
        for (int k = 0; k < 3; ++k) {
          if (d[k] == 0) {
            if (cam.eye[k] < base.lo[k] || cam.eye[k] > base.hi[k]) t1 = -1;
            continue;
          }
          const double ta = (base.lo[k] - cam.eye[k]) / d[k];
          const double tb = (base.hi[k] - cam.eye[k]) / d[k];
          t0 = std::max(t0, std::min(ta, tb));
          t1 = std::min(t1, std::max(ta, tb));
        }
        const double n = Length(d);
        t1 = std::max(t0, t1);
        // The chord [t0, t1] split where it crosses x = m.
        const double tm = d[0] != 0 ? std::clamp((m - cam.eye[0]) / d[0], t0, t1) : t1;
        // Each piece's medium by its midpoint (a chord may also lie on one side only).
        struct Piece {
          double len;
          bool b;
        } pieces[2];
        pieces[0] = {(tm - t0) * n, cam.eye[0] + (t0 + tm) / 2 * d[0] > m};
        pieces[1] = {(t1 - tm) * n, cam.eye[0] + (tm + t1) / 2 * d[0] > m};
        double want[4] = {0, 0, 0, 0}, keep = 1;
        for (const Piece& p : pieces) {
          const double sigma = p.b ? sigma_b : sigma_a;
          const float* col = p.b ? cb : ca;
          const double a = -std::expm1(-sigma * p.len);
          for (int k = 0; k < 3; ++k) want[k] += keep * col[k] * a;
          keep *= 1 - a;
        }
        want[3] = 1 - keep;
        for (int k = 0; k < 4; ++k) want[k] += keep * bgc[k];
        two_media += pieces[0].len > 0.05 && pieces[1].len > 0.05;
        for (int k = 0; k < 4; ++k) {
          const double er = std::abs(ref.pixel(px, py)[k] - want[k]);
          const double es = std::abs(splat.pixel(px, py)[k] - want[k]);
          worst_ref = std::max(worst_ref, er);
          worst_splat = std::max(worst_splat, es);
          if (failures > 8) continue;
          failures += er > 2e-5 || es > 2e-5;
          EXPECT_NEAR(ref.pixel(px, py)[k], want[k], 2e-5)
              << "reference pixel " << px << "," << py << " channel " << k;
          EXPECT_NEAR(splat.pixel(px, py)[k], want[k], 2e-5)
              << "splat pixel " << px << "," << py << " channel " << k;
        }
      }
    EXPECT_GT(two_media, uint64_t(cam.width) * cam.height / 20);  // rays through both slabs
    std::printf("[ info ] two media, eye %g,%g,%g: worst error reference %.3g, splat %.3g\n",
                cam.eye[0], cam.eye[1], cam.eye[2], worst_ref, worst_splat);
  }
}

// Two unit hexahedra sharing the face x = 1, with cell values 1 and 3, and a tetrahedron
// (value 5) on half of the second one's face x = 2 (its diagonal through the smallest
// index, as the split cuts it): the average puts 2 on the shared face's corners, 4 where
// the tet meets the second hexahedron, and each cell's own value on its other corners,
// whatever the number of tets a hexahedron was cut into.
TEST(CellData, AverageIsThePlainMeanOfIncidentCells) {
  const std::vector<double> points = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0,  // 0-3
                                      0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1,  // 4-7
                                      2, 0, 0, 2, 1, 0, 2, 0, 1, 2, 1, 1,  // 8-11
                                      3, 0, 0};                            // 12
  const std::vector<int64_t> conn = {0, 1, 2, 3, 4, 5, 6, 7,  1, 8,  9, 2, 5, 10, 11, 6,
                                     8, 9, 11, 12, 0, 1, 2};
  const std::vector<int64_t> offsets = {0, 8, 16, 20, 23};
  const std::vector<uint8_t> types = {12, 12, 10, 5};  // hex, hex, tet, and a triangle
  CellArrays a;
  a.source = "two hexes";
  a.points = points;
  a.connectivity = conn;
  a.offsets = offsets;
  a.types = types;
  a.cell_fields.push_back({"value", {1.0f, 3.0f, 5.0f, 100.0f}});  // the triangle's is unused
  Result<TetMesh> mesh = BuildMesh(a);
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  ASSERT_EQ(mesh->cell_fields.size(), 1u);

  Result<ScalarSource> avg = ResolveScalar(mesh.value(), "value", CellDataMode::kAverage);
  ASSERT_TRUE(avg.ok()) << avg.message();
  EXPECT_FALSE(avg->per_tet);
  EXPECT_TRUE(avg->cell_data);
  ASSERT_EQ(avg->values.size(), mesh->num_vertices());
  auto at = [&](double x, double y, double z) {
    for (uint32_t v = 0; v < mesh->num_vertices(); ++v) {
      const double* p = mesh->position(v);
      if (p[0] == x && p[1] == y && p[2] == z) return double(avg->values[v]);
    }
    ADD_FAILURE() << "no vertex at " << x << "," << y << "," << z;
    return 0.0;
  };
  for (double y : {0.0, 1.0})
    for (double z : {0.0, 1.0}) {
      EXPECT_EQ(at(0, y, z), 1.0) << y << "," << z;  // the first hexahedron only
      EXPECT_EQ(at(1, y, z), 2.0) << y << "," << z;  // the shared face
    }
  EXPECT_EQ(at(2, 0, 0), 4.0);  // second hexahedron and the tet
  EXPECT_EQ(at(2, 1, 0), 4.0);
  EXPECT_EQ(at(2, 1, 1), 4.0);
  EXPECT_EQ(at(2, 0, 1), 3.0);  // the second hexahedron only
  EXPECT_EQ(at(3, 0, 0), 5.0);  // the tet only
  EXPECT_EQ(avg->lo, 1.0);
  EXPECT_EQ(avg->hi, 5.0);

  Result<ScalarSource> constant = ResolveScalar(mesh.value(), "value");
  ASSERT_TRUE(constant.ok()) << constant.message();
  EXPECT_TRUE(constant->per_tet);
  ASSERT_EQ(constant->values.size(), mesh->num_tets());
  for (uint32_t t = 0; t < mesh->num_tets(); ++t)
    EXPECT_EQ(constant->values[t], a.cell_fields[0].values[mesh->cell_of(t)]) << t;
  EXPECT_EQ(constant->lo, 1.0);  // the triangle's 100 is not a tet's value
  EXPECT_EQ(constant->hi, 5.0);
  // The same through an explicit mode, and the default scalar is the cell field.
  EXPECT_EQ(ResolveScalar(mesh.value(), "", CellDataMode::kConstant)->values, constant->values);
  EXPECT_EQ(ResolveScalar(mesh.value(), "")->values, constant->values);
}

TEST(CellData, ResolveErrorsNameWhatExists) {
  const test::RenderScene& s = GetRenderScene("builtin:box,cells=2000");
  Result<ScalarSource> r = ResolveScalar(s.mesh, "", CellDataMode::kAverage);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("has no cell data"), std::string::npos) << r.message();
  TetMesh mesh = s.mesh;
  mesh.fields.push_back({"p", std::vector<float>(mesh.num_vertices(), 1.0f)});
  mesh.cell_fields.push_back({"c", std::vector<float>(mesh.input_cells, 2.0f)});
  r = ResolveScalar(mesh, "p", CellDataMode::kConstant);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("'p' is point data"), std::string::npos) << r.message();
  r = ResolveScalar(mesh, "nope");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("p, c (cell data), x (derived)"), std::string::npos) << r.message();
  // A point field wins over a cell field of its name unless cell data is asked for.
  mesh.cell_fields.push_back({"p", std::vector<float>(mesh.input_cells, 7.0f)});
  EXPECT_FALSE(ResolveScalar(mesh, "p")->cell_data);
  EXPECT_TRUE(ResolveScalar(mesh, "p", CellDataMode::kConstant)->per_tet);
  EXPECT_EQ(ResolveScalar(mesh, "p", CellDataMode::kConstant)->lo, 7.0);
  // A non-finite value in a cell of some tet.
  mesh.cell_fields[0].values[mesh.cell_of(5)] = std::numeric_limits<float>::quiet_NaN();
  r = ResolveScalar(mesh, "c");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("not finite"), std::string::npos) << r.message();
  // A per-tet scalar of the wrong size is refused by both renderers.
  ScalarSource wrong = ResolveScalar(mesh, "p", CellDataMode::kConstant).value();
  wrong.values.pop_back();
  const TransferFunction tf =
      TransferFunction::Create(test::TestTransferFunction(), 0, 1, s.diagonal).value();
  RenderSettings rs;
  rs.camera = test::OutsideCamera(s, 16, 12);
  rs.scalar = &wrong;
  rs.transfer = &tf;
  Result<Image> img = RenderSplat(mesh, s.Order(rs.camera), rs, nullptr);
  ASSERT_FALSE(img.ok());
  EXPECT_NE(img.message().find("one value per tet"), std::string::npos) << img.message();
  Result<ReferenceRenderer> ref = ReferenceRenderer::Create(mesh);
  ASSERT_TRUE(ref.ok());
  EXPECT_FALSE(ref->Render(rs, nullptr).ok());
}

// Real cell data: splat (exact order) against the reference, constant and averaged.
void CheckSplatAgainstReference(const std::string& name, const std::string& field,
                                size_t expect_values) {
  const test::RenderScene& s = GetRenderScene(test::SharedMesh(name));
  const ScalarField* f = s.mesh.cell_field(field);
  ASSERT_NE(f, nullptr) << name << " has no cell field " << field;
  EXPECT_EQ(f->values.size(), expect_values);
  for (const std::optional<CellDataMode> mode :
       {std::optional<CellDataMode>(), std::optional<CellDataMode>(CellDataMode::kAverage)}) {
    Result<ScalarSource> scalar = ResolveScalar(s.mesh, field, mode);
    ASSERT_TRUE(scalar.ok()) << scalar.message();
    EXPECT_EQ(scalar->per_tet, !mode);
    ASSERT_LT(scalar->lo, scalar->hi);
    const TransferFunction tf = TransferFunction::Create(test::TestTransferFunction(), scalar->lo,
                                                         scalar->hi, s.diagonal)
                                    .value();
    Vec3 eye;
    ASSERT_TRUE(test::FindEye(s, true, &eye));
    for (const Camera& cam : {test::OutsideCamera(s), test::InsideCamera(s, eye)}) {
      Image ref, splat;
      RenderStats stats;
      RenderBoth(s, scalar.value(), tf, cam, &ref, &splat, &stats);
      EXPECT_GT(stats.covered_pixels, stats.pixels / 20) << name;
      const double worst = test::Diff(ref, splat, kSplatTolerance).max_abs;
      EXPECT_LE(worst, kSplatTolerance) << name << (mode ? " average" : " constant");
      std::printf("[ info ] %s '%s' %s: max abs difference splat vs reference %.3g\n",
                  name.c_str(), field.c_str(), mode ? "average" : "constant", worst);
    }
  }
}

TEST(CellData, KieferStressSplatMatchesReference) {
  CheckSplatAgainstReference("kiefer.vtu", "Equivalent (von-Mises) Stress (psi)", 56786);
  // The file's own RangeMin / RangeMax of the array.
  const test::RenderScene& s = GetRenderScene(test::SharedMesh("kiefer.vtu"));
  const ScalarField& f = s.mesh.cell_fields.at(0);
  const auto [lo, hi] = std::minmax_element(f.values.begin(), f.values.end());
  EXPECT_FLOAT_EQ(*lo, 0.014034999534487724f);
  EXPECT_FLOAT_EQ(*hi, 23.268999099731445f);
  // No point fields: the default scalar is the stress, constant per cell.
  EXPECT_TRUE(s.scalar.per_tet);
  EXPECT_EQ(s.scalar.name, f.name);
}

TEST(CellData, PentaHexaPrismsSplatMatchesReference) {
  CheckSplatAgainstReference("PentaHexa.vtk", "scalar1", 210);
  // Every tet cut from one prism carries that prism's value.
  const test::RenderScene& s = GetRenderScene(test::SharedMesh("PentaHexa.vtk"));
  Result<ScalarSource> c = ResolveScalar(s.mesh, "scalar1");
  ASSERT_TRUE(c.ok());
  for (uint32_t t = 0; t < s.mesh.num_tets(); ++t)
    ASSERT_EQ(c->values[t], s.mesh.cell_field("scalar1")->values[s.mesh.cell_of(t)]);
}

// A VTU with a triangle between its tets and a cell array of three values, and a legacy
// structured grid with CELL_DATA: the volume cells' values, in their numbering.
TEST(CellData, ReadersKeepVolumeCellsValues) {
  const std::string vtu = R"(<VTKFile type="UnstructuredGrid" version="0.1">
<UnstructuredGrid><Piece NumberOfPoints="5" NumberOfCells="3">
<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">
0 0 0 1 0 0 0 1 0 0 0 1 1 1 1</DataArray></Points>
<Cells><DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 3 0 1 2 1 2 3 4</DataArray>
<DataArray type="Int32" Name="offsets" format="ascii">4 7 11</DataArray>
<DataArray type="UInt8" Name="types" format="ascii">10 5 10</DataArray></Cells>
<CellData><DataArray type="Float32" Name="stress" format="ascii">1.5 99 2.5</DataArray>
<DataArray type="Float32" Name="vec" NumberOfComponents="3" format="ascii">0 0 0 0 0 0 0 0 0</DataArray>
</CellData></Piece></UnstructuredGrid></VTKFile>
)";
  Result<RawMesh> r = ParseVtu(vtu, "tri.vtu");
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(r->cell_fields.size(), 1u);
  EXPECT_EQ(r->cell_fields[0].name, "stress");
  EXPECT_EQ(r->cell_fields[0].values, (std::vector<float>{1.5f, 2.5f}));
  EXPECT_TRUE(test::HasNote(r.value(), "skipped cell array 'vec'"));
  Result<TetMesh> mesh = FinishMesh(std::move(r).value());
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  EXPECT_EQ(ResolveScalar(mesh.value(), "stress")->values.size(), 2u);
  // A CellData array of the wrong length names the array.
  r = ParseVtu(test::Replace(vtu, "1.5 99 2.5", "1.5 99"), "short.vtu");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("'stress'"), std::string::npos) << r.message();

  const std::string grid = R"(# vtk DataFile Version 3.0
grid
ASCII
DATASET STRUCTURED_GRID
DIMENSIONS 3 2 2
POINTS 12 float
0 0 0 1 0 0 2 0 0 0 1 0 1 1 0 2 1 0
0 0 1 1 0 1 2 0 1 0 1 1 1 1 1 2 1 1
CELL_DATA 2
SCALARS heat float 1
LOOKUP_TABLE default
10 20
)";
  r = ParseVtkLegacy(grid, "grid.vtk");
  ASSERT_TRUE(r.ok()) << r.message();
  mesh = FinishMesh(std::move(r).value());
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  ASSERT_EQ(mesh->num_tets(), 10u);
  Result<ScalarSource> heat = ResolveScalar(mesh.value(), "heat");
  ASSERT_TRUE(heat.ok()) << heat.message();
  for (uint32_t t = 0; t < mesh->num_tets(); ++t) {
    double cx = 0;
    for (int k = 0; k < 4; ++k) cx += mesh->position(mesh->tet(t)[k])[0] / 4;
    EXPECT_EQ(heat->values[t], cx < 1 ? 10.0f : 20.0f) << t;  // cell i = 0 is x in [0, 1]
  }
  r = ParseVtkLegacy(test::Replace(grid, "CELL_DATA 2", "CELL_DATA 3"), "grid3.vtk");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("CELL_DATA 3 does not match the 2 cells of DIMENSIONS 3 x 2 x 2"),
            std::string::npos)
      << r.message();
}

}  // namespace
}  // namespace xmpvo
