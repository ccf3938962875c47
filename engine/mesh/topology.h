// SPDX-License-Identifier: Apache-2.0
// Topology: the view-independent structure of a TetMesh, computed once per mesh.
// Face k of tet t is the face opposite its vertex k; kTetFace[k] lists that face's
// vertices (local indices) so that (b-a) x (c-a) points out of the (positive) tet.
// A facet is encoded as 4*t+k.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

inline constexpr std::array<std::array<uint8_t, 3>, 4> kTetFace = {
    {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}}};

struct Topology {
  // Neighbour across face k of tet t at [4*t+k]; kNoCell on the boundary.
  std::vector<uint32_t> tet_neighbor;
  // Per tet, bit k set when face k has a neighbour: what per-view face loops need of
  // tet_neighbor in 1/16 of its size.
  std::vector<uint8_t> has_neighbor;
  // Interior faces, each once, as 4*t+k of the side with the smaller tet index.
  std::vector<uint32_t> interior_faces;
  // Boundary facets (4*t+k), in increasing order, and per boundary facet whether it lies
  // on the convex hull of the mesh (exact). Non-hull boundary facets are where cells can
  // hide each other across voids and gaps.
  std::vector<uint32_t> boundary_facets;
  std::vector<uint8_t> boundary_on_hull;
  uint32_t num_hull_facets = 0;
  // Connected components through shared faces: per tet, numbered in order of first tet.
  std::vector<uint32_t> component;
  uint32_t num_components = 0;

  uint32_t neighbor(uint32_t t, int k) const { return tet_neighbor[4 * size_t(t) + k]; }
  uint32_t num_boundary_facets() const { return uint32_t(boundary_facets.size()); }
};

// Builds the topology in expected linear time (vertex-to-tet incidence lists, parallel
// over tets). Fails, naming the mesh source and the cells' input indices, when a face is
// shared by more than two tets (non-manifold).
Result<Topology> BuildTopology(const TetMesh& mesh);

// The three vertex indices of facet 4*t+k, oriented outward.
inline std::array<uint32_t, 3> FacetVertices(const TetMesh& mesh, uint32_t facet) {
  const uint32_t* v = mesh.tet(facet >> 2);
  const auto& f = kTetFace[facet & 3];
  return {v[f[0]], v[f[1]], v[f[2]]};
}

}  // namespace xmpvo
