// SPDX-License-Identifier: Apache-2.0
// The viewpoint options shared by `xmpvo audit`, `xmpvo sort` and `xmpvo render`:
// --eye X,Y,Z [--target X,Y,Z [--up X,Y,Z] [--fov DEG] [--size WxH]]. With --target they
// describe a pinhole camera (engine/geometry/camera.h); without it just an eye. Without
// --eye and --target the camera frames the whole mesh (engine/geometry/camera_framing.h):
// [--view +x|-x|+y|-y|+z|-z|iso] [--zoom F] [--azimuth DEG] [--elevation DEG] [--fov] [--size].
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "engine/geometry/camera.h"
#include "engine/geometry/camera_framing.h"
#include "engine/mesh/tet_mesh.h"
#include "engine/sort/sort_types.h"
#include "engine/util/status.h"
#include "jobs/cli/cli_args.h"

namespace xmpvo {

// "X,Y,Z": three finite numbers separated by commas (spaces allowed around them).
// `option` names the option in the message, e.g. "--eye 1,2: expected X,Y,Z ...".
Result<Vec3> ParseVec3(const std::string& option, const std::string& value);

// "WxH": two integers from 1 to 16384, e.g. 640x360.
Result<std::pair<uint32_t, uint32_t>> ParseSize(const std::string& option,
                                                const std::string& value);

struct ViewArgs {
  Vec3 eye{0, 0, 0};
  std::optional<Camera> camera;  // when --target is given, or after FrameMesh
  // Without --eye and --target: how to frame the mesh once it is read (FrameMesh).
  std::optional<CameraFraming> framing;
};

// The option specs, for a command's CommandSpec::options.
std::vector<OptionSpec> ViewOptionSpecs();

// Reads the view options of `args`. --up needs --target, --target needs --eye; --view,
// --zoom, --azimuth and --elevation need neither (they frame the mesh); defaults up 0,0,1,
// fov 45, size 640x360, view iso. An unusable camera (target equal to the eye, up parallel
// to the view direction) is an error that says which.
Result<ViewArgs> ParseViewArgs(const Args& args);

// With `view->framing`, sets view->camera (and eye) to frame the mesh's vertex bounds.
Status FrameMesh(const TetMesh& mesh, ViewArgs* view);

// --method NAME (default xmpvo) and --grid N|adaptive (default 20), as `sort` and
// `render` take them. The error names the option.
Result<SortParams> ParseSortArgs(const Args& args);

}  // namespace xmpvo
