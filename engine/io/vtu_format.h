// VTK XML UnstructuredGrid .vtu: ascii, base64 binary, zlib-compressed and appended data, UInt32
// and UInt64 headers, either byte order; point-data arrays as scalar fields.
// Parse* never throws: every problem comes back as a Status naming `name` and the line
// or byte offset. The result still goes through FinishMesh.
#pragma once

#include <string>
#include <string_view>

#include "engine/mesh/raw_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

Result<RawMesh> ParseVtu(std::string_view bytes, const std::string& name);

}  // namespace xmpvo
