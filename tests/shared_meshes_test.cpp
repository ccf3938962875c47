// SPDX-License-Identifier: Apache-2.0
// Every real mesh in ../shared/meshes loads through LoadMesh and gets a topology whose
// counts agree with the file headers and with invariants of closed surfaces.
#include <gtest/gtest.h>

#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "test_paths.h"

namespace xmpvo {
namespace {

struct Expected {
  const char* file;
  uint32_t vertices;     // from the file header
  uint32_t input_cells;  // tetrahedra in the file (shared/meshes/README.md)
  int components;        // -1: not checked
};

void PrintTo(const Expected& e, std::ostream* os) { *os << e.file; }

class SharedMesh : public testing::TestWithParam<Expected> {};

TEST_P(SharedMesh, LoadsWithConsistentTopology) {
  const Expected& e = GetParam();
  Result<TetMesh> mesh = LoadMesh(test::SharedMesh(e.file));
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  EXPECT_EQ(mesh->num_vertices(), e.vertices);
  EXPECT_EQ(mesh->input_cells, e.input_cells);
  EXPECT_EQ(mesh->num_tets() + mesh->degenerate_cells.size(), e.input_cells);
  Result<Topology> topo = BuildTopology(mesh.value());
  ASSERT_TRUE(topo.ok()) << topo.message();
  // Each tet face is interior (counted twice) or boundary.
  EXPECT_EQ(2 * topo->interior_faces.size() + topo->num_boundary_facets(), 4u * mesh->num_tets());
  // A closed triangulated surface has 3F = 2E, so an even facet count.
  EXPECT_EQ(topo->num_boundary_facets() % 2, 0u);
  // All these meshes are nonconvex: some boundary facets are not on the hull.
  EXPECT_GT(topo->num_hull_facets, 0u);
  EXPECT_LT(topo->num_hull_facets, topo->num_boundary_facets());
  if (e.components >= 0) {
    EXPECT_EQ(topo->num_components, uint32_t(e.components));
  }
}

INSTANTIATE_TEST_SUITE_P(All, SharedMesh,
                         testing::Values(Expected{"spx.inp", 2896, 12936, -1},
                                         Expected{"spx.vtk", 2896, 12936, -1},
                                         Expected{"torus.vtk", 1800, 9216, 1},
                                         Expected{"post.vtk", 2288, 8750, -1},
                                         Expected{"raptor.vtu", 5992, 19409, -1},
                                         Expected{"ossicles.vtu", 1733, 5058, -1},
                                         Expected{"kiefer.vtu", 102578, 56786, -1},
                                         Expected{"t5_voids_50k.msh", 11338, 57384, 1},
                                         Expected{"trafo_h0.35.msh", 13480, 47892, 4},
                                         Expected{"hinge.node", 11557, 49746, 1},
                                         Expected{"manyholes_h0.2.msh", 41188, 171712, 1},
                                         // 60 pentagonal + 150 hexagonal prisms, split
                                         Expected{"PentaHexa.vtk", 401, 2028, 1}),
                         [](const testing::TestParamInfo<Expected>& param) {
                           std::string name = param.param.file;
                           for (char& c : name)
                             if (!isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

TEST(SharedMeshDefects, SpxFirstCellIsDegenerate) {
  Result<TetMesh> mesh = LoadMesh(test::SharedMesh("spx.inp"));
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  ASSERT_GE(mesh->degenerate_cells.size(), 1u);
  EXPECT_EQ(mesh->degenerate_cells[0].input_index, 0u);
  EXPECT_TRUE(mesh->degenerate_cells[0].repeated_vertex);
}

TEST(SharedMeshDefects, TorusHasMixedOrientation) {
  Result<TetMesh> mesh = LoadMesh(test::SharedMesh("torus.vtk"));
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  // "about half of its tets have negative orientation"
  EXPECT_GT(mesh->reoriented_cells, mesh->num_tets() / 4);
  EXPECT_LT(mesh->reoriented_cells, 3 * mesh->num_tets() / 4);
}

TEST(SharedMeshDefects, TetGenPrefixAndEitherFileName) {
  const std::string base = test::SharedMesh("hinge");
  for (const std::string& spec : {base, base + ".node", base + ".ele"}) {
    Result<TetMesh> mesh = LoadMesh(spec);
    ASSERT_TRUE(mesh.ok()) << spec << ": " << mesh.message();
    EXPECT_EQ(mesh->input_cells, 49746u);
  }
}

}  // namespace
}  // namespace xmpvo
