// SPDX-License-Identifier: Apache-2.0
#include "engine/mesh/structured_grid.h"

#include <gtest/gtest.h>

#include <string>

#include "engine/io/vtk_legacy_format.h"
#include "engine/io/vtu_format.h"
#include "engine/mesh/topology.h"
#include "engine/sort/order_file.h"
#include "reader_test_util.h"

namespace xmpvo {
namespace {

// A 3 x 2 x 2 grid of points (2 hexahedra, 10 tets), x = i, y = j, z = k.
const char kStructured[] =
    "# vtk DataFile Version 3.0\ns\nASCII\nDATASET STRUCTURED_GRID\nDIMENSIONS 3 2 2\n"
    "POINTS 12 float\n0 0 0 1 0 0 2 0 0 0 1 0 1 1 0 2 1 0 0 0 1 1 0 1 2 0 1 0 1 1 1 1 1 2 1 1\n"
    "POINT_DATA 12\nSCALARS t float 1\nLOOKUP_TABLE default\n0 1 2 3 4 5 6 7 8 9 10 11\n";
const char kRectilinear[] =
    "# vtk DataFile Version 3.0\nr\nASCII\nDATASET RECTILINEAR_GRID\nDIMENSIONS 3 2 2\n"
    "X_COORDINATES 3 float\n0 1 2\nY_COORDINATES 2 float\n0 1\nZ_COORDINATES 2 double\n0 1\n"
    "POINT_DATA 12\nSCALARS t float 1\nLOOKUP_TABLE default\n0 1 2 3 4 5 6 7 8 9 10 11\n"
    "CELL_DATA 2\nSCALARS h float 1\nLOOKUP_TABLE default\n5 6\n";

// `cell_data`: the file gives the cell field h = 5, 6 (per hexahedron, i fastest).
void ExpectTwoHexGrid(const Result<RawMesh>& r, bool cell_data = false) {
  ASSERT_TRUE(r.ok()) << r.message();
  test::ExpectConsistent(r.value());
  EXPECT_EQ(r->num_vertices(), 12u);
  EXPECT_EQ(r->num_tets(), 10u);
  EXPECT_EQ(r->positions[3 * 5], 2.0);  // point (2, 1, 0)
  EXPECT_EQ(r->positions[3 * 5 + 1], 1.0);
  EXPECT_EQ(r->tet_cell, (std::vector<uint32_t>{0, 0, 0, 0, 0, 1, 1, 1, 1, 1}));
  ASSERT_EQ(r->fields.size(), 1u);
  ASSERT_EQ(r->cell_fields.size(), cell_data ? 1u : 0u);
  if (cell_data) {
    EXPECT_EQ(r->cell_fields[0].values, (std::vector<float>{5, 6}));
  }
  Result<TetMesh> mesh = FinishMesh(r.value());
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  if (cell_data) {
    for (uint32_t t = 0; t < mesh->num_tets(); ++t) {
      EXPECT_EQ(mesh->cell_fields[0].values[mesh->cell_of(t)], mesh->cell_of(t) == 0 ? 5 : 6);
    }
  }
  Result<Topology> topo = BuildTopology(mesh.value());
  ASSERT_TRUE(topo.ok());
  EXPECT_EQ(topo->num_boundary_facets(), 20u);  // 10 quads of the box, 2 triangles each
  EXPECT_EQ(mesh->input_cell_types.at(0), (std::pair<std::string, uint64_t>{"hexahedron", 2}));
}

TEST(StructuredGrid, VtkLegacyStructuredAndRectilinear) {
  ExpectTwoHexGrid(ParseVtkLegacy(kStructured, "s.vtk"));
  ExpectTwoHexGrid(ParseVtkLegacy(kRectilinear, "r.vtk"), true);
}

TEST(StructuredGrid, VtkXmlStructuredAndRectilinear) {
  const std::string vts = R"(<VTKFile type="StructuredGrid" version="0.1">
<StructuredGrid WholeExtent="0 2 0 1 0 1"><Piece Extent="0 2 0 1 0 1">
<PointData><DataArray type="Float32" Name="t" format="ascii">0 1 2 3 4 5 6 7 8 9 10 11</DataArray></PointData>
<CellData><DataArray type="Float32" Name="h" format="ascii">5 6</DataArray></CellData>
<Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">
0 0 0 1 0 0 2 0 0 0 1 0 1 1 0 2 1 0 0 0 1 1 0 1 2 0 1 0 1 1 1 1 1 2 1 1</DataArray></Points>
</Piece></StructuredGrid></VTKFile>)";
  ExpectTwoHexGrid(ParseVtu(vts, "s.vts"), true);
  const std::string vtr = R"(<VTKFile type="RectilinearGrid" version="0.1">
<RectilinearGrid WholeExtent="0 2 0 1 0 1"><Piece Extent="0 2 0 1 0 1">
<PointData><DataArray type="Float32" Name="t" format="ascii">0 1 2 3 4 5 6 7 8 9 10 11</DataArray></PointData>
<CellData><DataArray type="Float32" Name="h" format="ascii">5 6</DataArray></CellData>
<Coordinates><DataArray type="Float64" format="ascii">0 1 2</DataArray>
<DataArray type="Float64" format="ascii">0 1</DataArray><DataArray type="Float64" format="ascii">0 1</DataArray>
</Coordinates></Piece></RectilinearGrid></VTKFile>)";
  ExpectTwoHexGrid(ParseVtu(vtr, "r.vtr"), true);
  EXPECT_TRUE(test::FailsWith(
      ParseVtu(test::Replace(vts, "Piece Extent=\"0 2 0 1 0 1\"", "Piece Extent=\"0 2 0 x\""),
               "s.vts"),
      "s.vts:2", "is not six integers"));
  EXPECT_TRUE(test::FailsWith(
      ParseVtu(
          test::Replace(
              vtr, "<DataArray type=\"Float64\" format=\"ascii\">0 1</DataArray>\n</Coordinates>",
              "\n</Coordinates>"),
          "r.vtr"),
      "r.vtr", "three DataArrays"));
}

TEST(StructuredGrid, BadVtkLegacyGrids) {
  EXPECT_TRUE(test::FailsWith(
      ParseVtkLegacy(test::Replace(kStructured, "DIMENSIONS 3 2 2", "DIMENSIONS 3 2 3"), "s.vtk"),
      "s.vtk", "POINTS 12 does not match DIMENSIONS 3 x 2 x 3"));
  EXPECT_TRUE(test::FailsWith(
      ParseVtkLegacy(test::Replace(kRectilinear, "Y_COORDINATES 2", "Y_COORDINATES 3"), "r.vtk"),
      "r.vtk:8", "Y_COORDINATES 3 does not match DIMENSIONS 2"));
  EXPECT_TRUE(
      test::FailsWith(ParseVtkLegacy(test::Replace(kStructured, "DIMENSIONS 3 2 2\n", ""), "s.vtk"),
                      "s.vtk", "no DIMENSIONS line"));
  test::FuzzStyle style;
  style.noise = "0123456789 -.\nXYZ_";
  test::FuzzReader(kRectilinear, "r.vtk", 200, 300, 5, style,
                   [](std::string_view v, const std::string& n) { return ParseVtkLegacy(v, n); });
}

TEST(StructuredGrid, CellsSidecarNamesTheInputCellOfEachTet) {
  Result<RawMesh> r = ParseVtkLegacy(kStructured, "s.vtk");
  ASSERT_TRUE(r.ok());
  Result<TetMesh> mesh = FinishMesh(std::move(r).value());
  ASSERT_TRUE(mesh.ok());
  const std::string path = ::testing::TempDir() + "/cells_sidecar.txt";
  ASSERT_TRUE(WriteOrderCellsFile(mesh.value(), {9, 0, 5, 4}, path).ok());
  Result<std::string> text = ReadFileBytes(path);
  ASSERT_TRUE(text.ok());
  const std::string body = text->substr(text->find("\n", text->find("# mesh")) + 1);
  EXPECT_EQ(body, "1\n0\n1\n0\n");
}

}  // namespace
}  // namespace xmpvo
