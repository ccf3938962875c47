// SPDX-License-Identifier: Apache-2.0
// MPVO's per-view classification of interior faces: for each face shared by cells A and
// B, the face's plane tells which of the two is behind (the eye's side is the front).
#pragma once

#include <cstdint>
#include <vector>

#include "engine/geometry/camera.h"
#include "engine/mesh/tet_mesh.h"
#include "engine/mesh/topology.h"

namespace xmpvo {

// Per tet, 8 bits: bit k (k = 0..3) set when the neighbour across face k is behind the tet
// (must come before it); bit 4+k set when that neighbour is in front (comes after). Both
// clear on the boundary and when the eye lies exactly in the face's plane: then no ray
// from the eye crosses the face, so neither cell can hide the other through it.
// Signs are exact (floating-point filter, exact fallback), so the two sides of a face
// always agree. Returns the number of interior-face arcs; `exact_fallbacks` counts the
// face sides the filter could not decide (each interior face is evaluated from both sides).
// With `visible` (per tet, 0 = outside the camera frustum), faces with an invisible cell on
// either side get no arc: no ray of the frame meets that cell.
uint64_t ClassifyFaces(const TetMesh& mesh, const Topology& topo, const Vec3& eye,
                       std::vector<uint8_t>& masks, uint64_t& exact_fallbacks,
                       const std::vector<uint8_t>* visible = nullptr);

// Per tet, 0 when all four vertices lie clearly outside one side plane of the camera's
// frustum (a conservative test: a cell any pixel ray meets is never 0), else 2 when no
// face's three vertices do (every neighbour is then visible too), else 1. Returns the
// count of invisible tets.
//
// With `blocks` (made once per mesh), a block of consecutive tets whose bounding box lies
// clearly outside one side plane, with a margin that covers every rounding of the
// per-vertex test, is marked 0 without reading its cells: on a path through a mesh most
// cells lie outside the frustum, in runs; a block whose box lies clearly inside all four
// side planes is marked 2 the same way. The same values as without it.
struct TetBlockBounds {
  static constexpr uint32_t kBlock = 64;  // tets per block
  std::vector<double> lo, hi;             // per block, 3 coordinates each
};
TetBlockBounds MakeTetBlockBounds(const TetMesh& mesh);
uint32_t CellsInFrustum(const TetMesh& mesh, const Camera& camera, std::vector<uint8_t>& visible,
                        const TetBlockBounds* blocks = nullptr);

}  // namespace xmpvo
