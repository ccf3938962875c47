// SPDX-License-Identifier: Apache-2.0
// VTK legacy .vtk UNSTRUCTURED_GRID: ASCII and BINARY (big-endian), versions 2-5 (5.x
// OFFSETS/CONNECTIVITY), POINT_DATA / CELL_DATA SCALARS and FIELD arrays as scalar fields,
// 10-node tets read as their 4 corners. Parse* never throws: every problem comes back as a
// Status naming `name` and the line or byte offset. The result still goes through FinishMesh.
//
// Details of ParseVtkLegacy:
// - The cell layout (count-prefixed list, or OFFSETS + CONNECTIVITY) is detected from the
//   content, not the version number. POINTS must come before CELLS, CELLS before CELL_TYPES.
// - One-component SCALARS and FIELD arrays of POINT_DATA and CELL_DATA become float
//   ScalarFields (names %XX-decoded as VTK writes them; cell data keeps the volume cells'
//   values, CELL_DATA must follow CELLS); multi-component arrays, VECTORS, NORMALS,
//   TENSORS, ... are skipped with a note, dataset FIELD data and
//   METADATA blocks and '#' comment lines between sections are skipped silently.
// - Cells: 10 tetra and 24 quadratic tetra (its 4 corners, with a note) go to RawMesh::tets
//   in file order; 11/12 count as hexahedra, 13 wedges, 14 pyramids, other 3D types as
//   other_volume_cells, 0-2D types as ignored_elements; an unknown type is an error.
// - Binary "long" is read as 8 bytes and "vtkIdType" as 4, as VTK writes them on LP64.
//   string/utf8_string arrays are skipped with a note; variant arrays are refused.
// Cost: one pass over the bytes; memory about twice the mesh arrays.
#pragma once

#include <string>
#include <string_view>

#include "engine/mesh/raw_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

Result<RawMesh> ParseVtkLegacy(std::string_view bytes, const std::string& name);
// Refuses a file whose first bytes do not start with the '# vtk DataFile Version' line.
Status CheckVtkLegacyHead(std::string_view head, const std::string& name);
// Writes a TetMesh (positions, tets, scalar fields) as VTK legacy ASCII 4.2, atomically:
// POINTS double with %.17g (exact round trip), CELLS/CELL_TYPES 10, and every field as
// POINT_DATA SCALARS float with %.9g (exact for floats), names %XX-encoded where needed;
// cell fields as CELL_DATA SCALARS, one value per tet written (its input cell's).
// Fails if a field's size differs from the vertex count, or if the file cannot be written.
Status WriteVtkLegacy(const TetMesh& mesh, const std::string& path);

}  // namespace xmpvo
