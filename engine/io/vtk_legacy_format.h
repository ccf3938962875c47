// VTK legacy .vtk UNSTRUCTURED_GRID: ASCII and BINARY (big-endian), versions 2-5 (5.x OFFSETS/CONNECTIVITY),
// POINT_DATA SCALARS / FIELD arrays as scalar fields, 10-node tets read as their 4 corners.
// Parse* never throws: every problem comes back as a Status naming `name` and the line
// or byte offset. The result still goes through FinishMesh.
#pragma once

#include <string>
#include <string_view>

#include "engine/mesh/raw_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

Result<RawMesh> ParseVtkLegacy(std::string_view bytes, const std::string& name);
// Writes a TetMesh (positions, tets, scalar fields) as VTK legacy ASCII 4.2, atomically.
Status WriteVtkLegacy(const TetMesh& mesh, const std::string& path);

}  // namespace xmpvo
