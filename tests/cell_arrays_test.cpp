// SPDX-License-Identifier: Apache-2.0
// BuildMesh: VTK-style arrays become the same TetMesh a reader makes; input indices are
// positions among all cells; bad arrays are refused with the cell and its VTK type named.
#include "engine/io/cell_arrays.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

namespace xmpvo {
namespace {

const std::vector<double> kPoints = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};

TEST(CellArrays, TetsAndSkippedTriangleKeepInputIndices) {
  // tet, triangle, tet (the second one inverted: FinishMesh re-orients it).
  const std::vector<int64_t> conn = {0, 1, 2, 3, 0, 1, 2, 2, 1, 3, 4};
  const std::vector<int64_t> offsets = {0, 4, 7, 11};
  const std::vector<uint8_t> types = {10, 5, 10};
  CellArrays a;
  a.points = kPoints, a.connectivity = conn, a.offsets = offsets, a.types = types;
  a.point_fields = {{"f", {0, 1, 2, 3, 4}}};
  Result<TetMesh> mesh = BuildMesh(a);
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  EXPECT_EQ(mesh->num_tets(), 2u);
  EXPECT_EQ(mesh->num_vertices(), 5u);
  EXPECT_EQ(mesh->ignored_elements, 1u);
  std::vector<uint32_t> inputs = mesh->tet_input;
  std::sort(inputs.begin(), inputs.end());
  EXPECT_EQ(inputs, (std::vector<uint32_t>{0, 2}));
  EXPECT_EQ(mesh->reoriented_cells, 1u);
  ASSERT_NE(mesh->field("f"), nullptr);
}

TEST(CellArrays, HexahedraAreSplitAndKeepTheirCellIndex) {
  // A triangle (skipped, but counted in the indices), then a unit cube as VTK hexahedron.
  const std::vector<double> cube = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0,
                                    0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
  const std::vector<int64_t> conn = {0, 1, 2, 0, 1, 2, 3, 4, 5, 6, 7};
  const std::vector<int64_t> offsets = {0, 3, 11};
  const std::vector<uint8_t> types = {5, 12};
  CellArrays a;
  a.points = cube, a.connectivity = conn, a.offsets = offsets, a.types = types;
  Result<TetMesh> mesh = BuildMesh(a);
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  EXPECT_GE(mesh->num_tets(), 5u);
  EXPECT_LE(mesh->num_tets(), 6u);
  EXPECT_EQ(mesh->ignored_elements, 1u);
  double volume = 0;
  for (uint32_t t = 0; t < mesh->num_tets(); ++t) {
    EXPECT_EQ(mesh->cell_of(t), 1u);
    const double* p[4];
    for (int k = 0; k < 4; ++k) p[k] = &mesh->positions[3 * size_t(mesh->tet_vertex[4 * t + k])];
    double u[3], v[3], w[3];
    for (int c = 0; c < 3; ++c) u[c] = p[1][c] - p[0][c], v[c] = p[2][c] - p[0][c], w[c] = p[3][c] - p[0][c];
    volume += std::abs(u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
                       u[2] * (v[0] * w[1] - v[1] * w[0])) / 6;
  }
  EXPECT_NEAR(volume, 1.0, 1e-12);
}

TEST(CellArrays, RefusesBadArraysNamingTheCell) {
  const std::vector<int64_t> conn = {0, 1, 2, 3, 0, 1, 2, 3, 4, 0, 1, 2};
  const std::vector<int64_t> offsets = {0, 4, 12};
  CellArrays a;
  a.points = kPoints, a.connectivity = conn, a.offsets = offsets;
  const std::vector<uint8_t> polyhedron = {10, 42};
  a.types = polyhedron;
  Result<TetMesh> r = BuildMesh(a);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("polyhedr"), std::string::npos) << r.message();

  const std::vector<uint8_t> tets = {10, 10};
  a.types = tets;
  r = BuildMesh(a);  // the second cell has 8 points
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("cell 1 (VTK type 10): has type 10"), std::string::npos)
      << r.message();
  EXPECT_NE(r.message().find("8 vertices; it needs 4"), std::string::npos) << r.message();

  const std::vector<int64_t> out_of_range = {0, 1, 2, 7};
  const std::vector<int64_t> one = {0, 4};
  const std::vector<uint8_t> tet = {10};
  a.connectivity = out_of_range, a.offsets = one, a.types = tet;
  r = BuildMesh(a);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("point index 7 out of range (5 points)"), std::string::npos);

  const std::vector<uint8_t> unknown = {200};
  a.connectivity = conn, a.types = unknown;
  const std::vector<int64_t> four = {0, 4};
  a.offsets = four;
  a.connectivity = std::span<const int64_t>(conn.data(), 4);
  r = BuildMesh(a);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("VTK type 200"), std::string::npos) << r.message();

  a.types = tet;
  const std::vector<int64_t> short_offsets = {0};
  a.offsets = short_offsets;
  EXPECT_FALSE(BuildMesh(a).ok());
  const std::vector<double> ragged = {0, 0};
  a.points = ragged;
  EXPECT_FALSE(BuildMesh(a).ok());
}

}  // namespace
}  // namespace xmpvo
