// SPDX-License-Identifier: Apache-2.0
// Loading and saving meshes by name: `builtin:SCENE[,key=value...]` or a file whose
// extension picks the reader (.vtk, .vtu, .msh, .inp, .node/.ele or a TetGen prefix).
#pragma once

#include <string>

#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

struct LoadOptions {
  // Renumber the vertices and cells of a mesh read from a file along a Hilbert curve (see
  // spatial_reorder.h): the sorts' memory access follows space, which pays back the
  // reordering's cost at load within a frame. Embedded scenes keep their generation order
  // (grid slabs), which measured faster still (figures: docs/design-notes.md).
  bool reorder = true;
};

// Reads (or generates) and validates the mesh. Never throws: unknown formats, unreadable
// or malformed files come back as a Status naming the file and what to do.
Result<TetMesh> LoadMesh(const std::string& spec, const LoadOptions& options = {});

// Writes by extension: .vtk (VTK legacy ASCII) or .node/.ele/no extension (TetGen pair).
Status SaveMesh(const TetMesh& mesh, const std::string& path);

// One line listing the accepted inputs, for --help and error messages.
const char* MeshFormatsHelp();

}  // namespace xmpvo
