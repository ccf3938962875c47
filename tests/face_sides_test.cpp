// SPDX-License-Identifier: Apache-2.0
// ClassifyFaces against the definition: every face side's bits are the exact sign of
// Orient3d(face, eye), from both sides, on ordinary and degenerate eyes, with and
// without a camera frustum.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "engine/geometry/predicates.h"
#include "engine/io/mesh_io.h"
#include "engine/mesh/topology.h"
#include "engine/sort/face_sides.h"
#include "test_paths.h"

namespace xmpvo {
namespace {

struct Checked {
  uint64_t arcs = 0;     // interior faces with a nonzero sign, each once
  uint64_t edge_on = 0;  // interior faces whose plane holds the eye
};

// Checks every mask bit against Orient3d; `visible` as ClassifyFaces took it.
Checked ExpectMasksExact(const TetMesh& mesh, const Topology& topo, const Vec3& eye,
                         const std::vector<uint8_t>& masks, const std::vector<uint8_t>* visible,
                         const std::string& what) {
  Checked out;
  if (masks.size() != mesh.num_tets()) {
    ADD_FAILURE() << what << ": " << masks.size() << " masks for " << mesh.num_tets() << " tets";
    return out;
  }
  for (uint32_t t = 0; t < mesh.num_tets(); ++t) {
    const bool t_visible = !visible || (*visible)[t];
    for (int k = 0; k < 4; ++k) {
      const uint32_t n = topo.neighbor(t, k);
      const bool behind = masks[t] & (1u << k), front = masks[t] & (1u << (4 + k));
      const bool modelled = n != kNoCell && t_visible && (!visible || (*visible)[n]);
      if (!modelled) {
        if (behind || front) {
          ADD_FAILURE() << what << ": tet " << t << " face " << k << " has no modelled neighbour";
          return out;
        }
        continue;
      }
      const auto f = FacetVertices(mesh, 4 * t + k);
      const int side =
          Orient3d(mesh.position(f[0]), mesh.position(f[1]), mesh.position(f[2]), eye.data());
      if (front != (side > 0) || behind != (side < 0)) {
        ADD_FAILURE() << what << ": tet " << t << " face " << k << " sign " << side << ", mask "
                      << int(masks[t]);
        return out;
      }
      if (t < n) {
        out.arcs += side != 0;
        out.edge_on += side == 0;
      }
    }
  }
  return out;
}

// Batches of 16 tets meet ragged ends: cell counts that are no multiple of 16 (1950, 3121,
// 57384); eyes on a vertex, on face planes (integer eyes of the generated scenes) and
// ordinary ones, inside and outside.
TEST(ClassifyFaces, EveryBitIsTheExactSignOfItsFace) {
  const std::vector<std::string> specs = {"builtin:box,cells=2000", "builtin:cheese,cells=3001",
                                          test::SharedMesh("t5_voids_50k.msh")};
  std::mt19937_64 rng(7);
  for (const std::string& spec : specs) {
    Result<TetMesh> mesh = LoadMesh(spec);
    ASSERT_TRUE(mesh.ok()) << mesh.message();
    Result<Topology> topo = BuildTopology(mesh.value());
    ASSERT_TRUE(topo.ok()) << topo.message();
    Vec3 lo = {1e300, 1e300, 1e300}, hi = {-1e300, -1e300, -1e300};
    for (uint32_t v = 0; v < mesh->num_vertices(); ++v)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], mesh->position(v)[k]);
        hi[k] = std::max(hi[k], mesh->position(v)[k]);
      }
    std::uniform_real_distribution<double> u(-0.3, 1.3);
    std::vector<Vec3> eyes;
    for (int i = 0; i < 4; ++i)  // inside and outside the box
      eyes.push_back({lo[0] + u(rng) * (hi[0] - lo[0]), lo[1] + u(rng) * (hi[1] - lo[1]),
                      lo[2] + u(rng) * (hi[2] - lo[2])});
    const double* v0 = mesh->position(mesh->tet(mesh->num_tets() / 2)[0]);
    eyes.push_back({v0[0], v0[1], v0[2]});  // on a vertex: its faces' planes all hold it
    eyes.push_back({std::round(0.5 * (lo[0] + hi[0])), std::round(0.5 * (lo[1] + hi[1])),
                    std::round(hi[2] + 2)});  // integer: on grid planes of the scenes
    uint64_t edge_on = 0;
    for (const Vec3& eye : eyes) {
      const std::string what = spec + " eye " + std::to_string(eye[0]) + "," +
                               std::to_string(eye[1]) + "," + std::to_string(eye[2]);
      std::vector<uint8_t> masks;
      uint64_t fallbacks = 0;
      const uint64_t arcs = ClassifyFaces(mesh.value(), topo.value(), eye, masks, fallbacks);
      const Checked c = ExpectMasksExact(mesh.value(), topo.value(), eye, masks, nullptr, what);
      EXPECT_EQ(arcs, c.arcs) << what;
      edge_on += c.edge_on;
    }
    EXPECT_GT(edge_on, 0u) << spec << ": the vertex eye lies in some face planes";
  }
}

TEST(ClassifyFaces, FacesOfCellsOutsideTheFrustumGetNoArc) {
  Result<TetMesh> mesh = LoadMesh("builtin:cheese,cells=5000");
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  Result<Topology> topo = BuildTopology(mesh.value());
  ASSERT_TRUE(topo.ok());
  Camera cam;
  cam.eye = {5.3, 6.1, 7.7};
  cam.target = {8, 8, 3};
  cam.fov_deg = 40;
  cam.width = 64;
  cam.height = 48;
  std::vector<uint8_t> visible;
  ASSERT_GT(CellsInFrustum(mesh.value(), cam, visible), 0u);
  // 2: visible with every neighbour visible (what lets the classification skip them).
  uint32_t inner = 0, edge = 0;
  for (uint32_t t = 0; t < mesh->num_tets(); ++t) {
    ASSERT_LE(visible[t], 2);
    inner += visible[t] == 2;
    edge += visible[t] == 1;
    if (visible[t] != 2) continue;
    for (int k = 0; k < 4; ++k) {
      const uint32_t n = topo->neighbor(t, k);
      if (n != kNoCell) {
        EXPECT_NE(visible[n], 0) << t << " " << k;
      }
    }
  }
  EXPECT_GT(inner, 0u);
  EXPECT_GT(edge, 0u);
  std::vector<uint8_t> masks;
  uint64_t fallbacks = 0;
  const uint64_t arcs =
      ClassifyFaces(mesh.value(), topo.value(), cam.eye, masks, fallbacks, &visible);
  const Checked c =
      ExpectMasksExact(mesh.value(), topo.value(), cam.eye, masks, &visible, "camera");
  EXPECT_EQ(arcs, c.arcs);
  EXPECT_GT(arcs, 0u);
}

TEST(Topology, HasNeighborMatchesTheNeighbourArray) {
  Result<TetMesh> mesh = LoadMesh("builtin:islands,cells=3000");
  ASSERT_TRUE(mesh.ok()) << mesh.message();
  Result<Topology> topo = BuildTopology(mesh.value());
  ASSERT_TRUE(topo.ok());
  ASSERT_EQ(topo->has_neighbor.size(), mesh->num_tets());
  for (uint32_t t = 0; t < mesh->num_tets(); ++t)
    for (int k = 0; k < 4; ++k)
      EXPECT_EQ(bool(topo->has_neighbor[t] & (1u << k)), topo->neighbor(t, k) != kNoCell);
}

}  // namespace
}  // namespace xmpvo
