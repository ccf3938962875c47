// VTK cell type numbers (vtkCellType.h) as xmpvo sees them. The legacy .vtk and the XML
// .vtu readers share this so that both classify and count cells the same way: tetrahedra
// (linear or 10-node) become RawMesh::tets, every other known type is only counted.
#pragma once

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <string>

#include "engine/mesh/raw_mesh.h"

namespace xmpvo {

enum class VtkCellKind {
  kTet,           // 10 VTK_TETRA
  kQuadraticTet,  // 24 VTK_QUADRATIC_TETRA: read as its 4 corners
  kHex,           // 11 VTK_VOXEL, 12 VTK_HEXAHEDRON
  kWedge,         // 13
  kPyramid,       // 14
  kOtherVolume,   // other 3D types (quadratic, Lagrange, Bezier, polyhedron, ...)
  kLowerDim,      // 0D-2D types
  kUnknown        // a number VTK does not define
};

inline VtkCellKind ClassifyVtkCell(int64_t type) {
  static constexpr int64_t kOtherVolume[] = {15, 16, 25, 26, 27, 29, 31, 32, 33, 37, 41, 42, 55,
                                             56, 64, 65, 66, 67, 71, 72, 73, 74, 78, 79, 80, 81};
  static constexpr int64_t kLowerDim[] = {0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  21,
                                          22, 23, 28, 30, 34, 35, 36, 51, 52, 53, 54,
                                          60, 61, 62, 63, 68, 69, 70, 75, 76, 77};
  if (type == 10) return VtkCellKind::kTet;
  if (type == 24) return VtkCellKind::kQuadraticTet;
  if (type == 11 || type == 12) return VtkCellKind::kHex;
  if (type == 13) return VtkCellKind::kWedge;
  if (type == 14) return VtkCellKind::kPyramid;
  if (std::find(std::begin(kOtherVolume), std::end(kOtherVolume), type) != std::end(kOtherVolume))
    return VtkCellKind::kOtherVolume;
  if (std::find(std::begin(kLowerDim), std::end(kLowerDim), type) != std::end(kLowerDim))
    return VtkCellKind::kLowerDim;
  return VtkCellKind::kUnknown;
}

// True for the kinds whose corners go to RawMesh::tets.
inline bool IsVtkTet(VtkCellKind kind) {
  return kind == VtkCellKind::kTet || kind == VtkCellKind::kQuadraticTet;
}

// Counts a cell that is neither a tetrahedron nor unknown in its RawMesh tally; the readers
// handle those two themselves (tets are read, unknown types are an error).
inline void CountNonTetVtkCell(VtkCellKind kind, RawMesh& raw) {
  switch (kind) {
    case VtkCellKind::kHex:
      ++raw.hexahedra;
      break;
    case VtkCellKind::kWedge:
      ++raw.wedges;
      break;
    case VtkCellKind::kPyramid:
      ++raw.pyramids;
      break;
    case VtkCellKind::kOtherVolume:
      ++raw.other_volume_cells;
      break;
    case VtkCellKind::kLowerDim:
      ++raw.ignored_elements;
      break;
    case VtkCellKind::kTet:
    case VtkCellKind::kQuadraticTet:
    case VtkCellKind::kUnknown:
      break;
  }
}

// The note both readers leave when they read `count` > 0 10-node tetrahedra as corners.
inline void NoteQuadraticVtkTets(uint64_t count, RawMesh& raw) {
  if (count > 0)
    raw.notes.push_back("read " + std::to_string(count) + " 10-node tetrahedra as their 4 corners");
}

}  // namespace xmpvo
