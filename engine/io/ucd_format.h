// SPDX-License-Identifier: Apache-2.0
// AVS UCD .inp (ASCII): the format of the SPX and Blunt Fin data sets; node data as fields,
// cell data (by cell id) as cell fields of the volume cells.
// Parse* never throws: every problem comes back as a Status naming `name` and the line
// or byte offset. The result still goes through FinishMesh.
#pragma once

#include <string>
#include <string_view>

#include "engine/mesh/raw_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

Result<RawMesh> ParseUcd(std::string_view bytes, const std::string& name);
// Refuses binary first bytes and a first line (after '#' comments) that is not a number.
Status CheckUcdHead(std::string_view head, const std::string& name);

}  // namespace xmpvo
