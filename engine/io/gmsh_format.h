// SPDX-License-Identifier: Apache-2.0
// Gmsh .msh 2.2 and 4.1, ASCII and binary. Tetrahedra (4- and 10-node) are read; other
// elements are ignored and counted; $NodeData scalars become fields, $ElementData scalars
// cell fields (the volume elements' values, by element tag).
// Parse* never throws: every problem comes back as a Status naming `name` and the line
// or byte offset. The result still goes through FinishMesh.
#pragma once

#include <string>
#include <string_view>

#include "engine/mesh/raw_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

Result<RawMesh> ParseGmsh(std::string_view bytes, const std::string& name);
// Refuses a file whose first bytes do not start with $MeshFormat.
Status CheckGmshHead(std::string_view head, const std::string& name);

}  // namespace xmpvo
