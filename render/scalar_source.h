// SPDX-License-Identifier: Apache-2.0
// The scalar a render uses: a field of the mesh by name, or a derived one for meshes
// without fields (most of ../shared/meshes and every builtin scene):
//   x, y, z     the vertex coordinate;
//   distance    the distance from the centre of the mesh's bounding box.
// A point field wins over a cell field of the same name, and both over a derived name
// they shadow. The default (empty name) is the mesh's first point field, else its first
// cell field, else `distance`.
//
// Cell data (TetMesh::cell_fields, one value per input cell) is rendered constant in each
// cell (ScalarSource::per_tet) unless averaged to the vertices on request: each vertex then
// gets the plain mean of the cells around it, as VTK's vtkCellDataToPointData and
// ParaView's "Cell Data to Point Data" compute it (every incident input cell counts once,
// whatever its size or how many tets it was cut into), so the image matches what those
// users see, and the field is linear in each tet like point data.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

// How a cell field becomes the render's scalar.
enum class CellDataMode : uint8_t {
  kConstant,  // one value per tet: the cell's own value, constant in it
  kAverage,   // one value per vertex: the mean over its incident cells, linear in each tet
};
// "constant" / "average"; nullopt for anything else.
std::optional<CellDataMode> ParseCellDataMode(std::string_view text);
const char* CellDataModeName(CellDataMode mode);

struct ScalarSource {
  std::string name;  // as resolved (e.g. "density", or "distance")
  bool derived = false;
  // The field is cell data: constant per tet (per_tet) or averaged to the vertices.
  bool cell_data = false;
  // One per vertex (linear in each tet), or with `per_tet` one per tet (constant in it:
  // cell data, all tets of an input cell carrying its value).
  std::vector<float> values;
  bool per_tet = false;
  double lo = 0, hi = 0;  // min and max over the values (averaged: over vertices of tets)
};

// `cell_data` unset: the name as above, a cell field constant per cell. Set: the cell
// field of that name (the first one when `name` is empty) made per tet or averaged; an
// error when the mesh has no such cell field. Fails with the list of available names
// (point, cell and derived) when `name` is none of them.
Result<ScalarSource> ResolveScalar(const TetMesh& mesh, const std::string& name,
                                   std::optional<CellDataMode> cell_data = std::nullopt);

// The mesh's bounding-box diagonal (0 for an empty mesh).
double BoundingDiagonal(const TetMesh& mesh);

}  // namespace xmpvo
