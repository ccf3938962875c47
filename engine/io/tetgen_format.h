// SPDX-License-Identifier: Apache-2.0
// TetGen .node + .ele: 0- or 1-based, node attributes as fields.
// Parse* never throws: every problem comes back as a Status naming `name` and the line
// or byte offset. The result still goes through FinishMesh.
#pragma once

#include <string>
#include <string_view>

#include "engine/mesh/raw_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

Result<RawMesh> ParseTetGen(std::string_view node_bytes, const std::string& node_name,
                            std::string_view ele_bytes, const std::string& ele_name);
// Refuses a .node or .ele file whose first line (after '#' comments) is not a number.
Status CheckTetGenHead(std::string_view head, const std::string& name);
// Writes PREFIX.node and PREFIX.ele (0-based, fields as node attributes), atomically.
Status WriteTetGen(const TetMesh& mesh, const std::string& prefix);

}  // namespace xmpvo
