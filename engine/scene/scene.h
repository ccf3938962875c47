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

// The scenes there are: box, cheese, islands, rings, graded, cycle.
const std::vector<SceneInfo>& ListScenes();

// `spec` is what follows "builtin:", e.g. "cheese,cells=100000,seed=7". Keys common to
// all scenes: cells (approximate target tet count, 1000..4e6+), seed. Unknown scenes,
// unknown keys and bad values are errors that list what is accepted.
Result<RawMesh> MakeScene(std::string_view spec);

}  // namespace xmpvo
