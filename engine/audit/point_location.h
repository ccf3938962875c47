// SPDX-License-Identifier: Apache-2.0
// PointLocation: the cells whose closed tetrahedron contains a point, decided exactly
// (Orient3d), e.g. where the eye is. Shared by the order audit and the reference renderer.
// Cost: one pass over all tets with a bounding-box filter (docs/design-notes.md).
#pragma once

#include <cstdint>
#include <vector>

#include "engine/geometry/camera.h"
#include "engine/mesh/tet_mesh.h"

namespace xmpvo {

struct LocatedCell {
  uint32_t tet;
  uint8_t on_faces;  // bit k: the point lies on the plane of face k (kTetFace[k])
};

// Every tet whose closed tetrahedron contains `p` (on a face, edge or vertex included),
// sorted by tet index. Empty when `p` is in no cell.
std::vector<LocatedCell> LocatePoint(const TetMesh& mesh, const Vec3& p);

}  // namespace xmpvo
