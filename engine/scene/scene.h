// SPDX-License-Identifier: Apache-2.0
// Embedded scenes: procedural tetrahedral meshes built by xmpvo itself, named
// `builtin:NAME[,key=value...]` wherever a mesh path is accepted.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "engine/mesh/raw_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

struct SceneInfo {
  std::string name;
  std::string description;  // one line, for --help and the README
};

// The scenes there are: box, cheese, islands, rings, graded, cycle, slivers, intersecting.
const std::vector<SceneInfo>& ListScenes();

// `spec` is what follows "builtin:", e.g. "cheese,cells=100000,seed=7". Keys common to
// all scenes: cells (approximate target tet count, 1000..4e6+), seed, and four that alter
// the built mesh, for stability tests (applied in this order; none given: the scene as is):
//   degenerate=K        K zero-volume cells appended (a repeated vertex, or four coplanar
//                       vertices); readers keep them out of sorting (degenerate_cells);
//   duplicate=unused    every vertex stored twice, the copies referenced by no cell;
//   duplicate=crack     the same, and the cells beyond the middle of the bounding box in x
//                       use the copies: a crack of coincident boundary facets;
//   scale=S, offset=D   every coordinate p -> p * S + D.
// Unknown scenes, unknown keys and bad values are errors that list what is accepted.
Result<RawMesh> MakeScene(std::string_view spec);

}  // namespace xmpvo
