// The per-vertex scalar a render uses: a field of the mesh by name, or a derived one for
// meshes without fields (most of ../shared/meshes and every builtin scene):
//   x, y, z     the vertex coordinate;
//   distance    the distance from the centre of the mesh's bounding box.
// A mesh field wins over a derived name it shadows. The default (empty name) is the
// mesh's first field, else `distance`.
#pragma once

#include <string>
#include <vector>

#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

struct ScalarSource {
  std::string name;  // as resolved (e.g. "density", or "distance")
  bool derived = false;
  // One per vertex (linear in each tet), or with `per_tet` one per tet (constant in it:
  // cell data, all tets of an input cell carrying its value).
  std::vector<float> values;
  bool per_tet = false;
  double lo = 0, hi = 0;      // min and max over the values
};

// Fails with the list of available names when `name` is neither a field nor derived.
Result<ScalarSource> ResolveScalar(const TetMesh& mesh, const std::string& name);

// The mesh's bounding-box diagonal (0 for an empty mesh).
double BoundingDiagonal(const TetMesh& mesh);

}  // namespace xmpvo
