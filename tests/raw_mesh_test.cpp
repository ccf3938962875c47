// SPDX-License-Identifier: Apache-2.0
#include "engine/mesh/raw_mesh.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace xmpvo {
namespace {

// Two tets sharing the face (1,2,3); the second is given inverted.
RawMesh TwoTets() {
  RawMesh raw;
  raw.source = "two.test";
  raw.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  raw.tets = {0, 1, 2, 3, 4, 1, 2, 3};
  return raw;
}

TEST(FinishMesh, ReorientsInvertedTets) {
  Result<TetMesh> mesh = FinishMesh(TwoTets());
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  EXPECT_EQ(mesh->num_tets(), 2u);
  // (4,1,2,3): det[(1,0,0)-(1,1,1), ...] is negative, so it is flipped.
  EXPECT_EQ(mesh->reoriented_cells, 1u);
  EXPECT_EQ(mesh->tet_input, (std::vector<uint32_t>{0, 1}));
  EXPECT_EQ(mesh->input_cells, 2u);
}

TEST(FinishMesh, SeparatesDegenerateCells) {
  RawMesh raw = TwoTets();
  raw.positions.insert(raw.positions.end(), {0.5, 0.5, 0});  // vertex 5, coplanar with 0,1,2
  raw.tets.insert(raw.tets.end(), {0, 0, 1, 2});             // repeated vertex
  raw.tets.insert(raw.tets.end(), {0, 1, 2, 5});             // zero volume
  Result<TetMesh> mesh = FinishMesh(raw);
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  EXPECT_EQ(mesh->num_tets(), 2u);
  ASSERT_EQ(mesh->degenerate_cells.size(), 2u);
  EXPECT_EQ(mesh->degenerate_cells[0].input_index, 2u);
  EXPECT_TRUE(mesh->degenerate_cells[0].repeated_vertex);
  EXPECT_EQ(mesh->degenerate_cells[1].input_index, 3u);
  EXPECT_FALSE(mesh->degenerate_cells[1].repeated_vertex);
  EXPECT_EQ(mesh->input_cells, 4u);
}

TEST(FinishMesh, RefusesOutOfRangeIndexNamingTheCell) {
  RawMesh raw = TwoTets();
  raw.tets[6] = 99;
  Result<TetMesh> mesh = FinishMesh(raw);
  ASSERT_FALSE(mesh.ok());
  EXPECT_NE(mesh.message().find("two.test"), std::string::npos);
  EXPECT_NE(mesh.message().find("cell 1"), std::string::npos);
  EXPECT_NE(mesh.message().find("vertex 99"), std::string::npos);
}

TEST(FinishMesh, RefusesNonFiniteCoordinates) {
  RawMesh raw = TwoTets();
  raw.positions[4] = std::numeric_limits<double>::quiet_NaN();
  Result<TetMesh> mesh = FinishMesh(raw);
  ASSERT_FALSE(mesh.ok());
  EXPECT_NE(mesh.message().find("vertex 1"), std::string::npos);
}

TEST(FinishMesh, RefusesHexahedraSayingHowManyAndWhatToDo) {
  RawMesh raw = TwoTets();
  raw.hexahedra = 3;
  raw.wedges = 1;
  Result<TetMesh> mesh = FinishMesh(raw);
  ASSERT_FALSE(mesh.ok());
  EXPECT_NE(mesh.message().find("3 hexahedra"), std::string::npos);
  EXPECT_NE(mesh.message().find("1 wedges"), std::string::npos);
  EXPECT_NE(mesh.message().find("Tetrahedralize"), std::string::npos);
}

TEST(FinishMesh, RefusesMeshWithoutTets) {
  RawMesh raw = TwoTets();
  raw.tets.clear();
  raw.ignored_elements = 12;
  EXPECT_FALSE(FinishMesh(raw).ok());
}

TEST(FinishMesh, RefusesFieldOfWrongLength) {
  RawMesh raw = TwoTets();
  raw.fields.push_back({"t", {1, 2, 3}});
  Result<TetMesh> mesh = FinishMesh(raw);
  ASSERT_FALSE(mesh.ok());
  EXPECT_NE(mesh.message().find("'t'"), std::string::npos);
}

}  // namespace
}  // namespace xmpvo
