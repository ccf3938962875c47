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

// VTK type number -> shape: 10 tetra, 24 quadratic tetra, 11/12 voxel and hexahedron,
// 13 wedge, 14 pyramid, other 3D types, 0D-2D types, or unknown.
inline CellShape ClassifyVtkCell(int64_t type) {
  static constexpr int64_t kOtherVolume[] = {15, 16, 25, 26, 27, 29, 31, 32, 33, 37, 41, 42, 55,
                                             56, 64, 65, 66, 67, 71, 72, 73, 74, 78, 79, 80, 81};
  static constexpr int64_t kLowerDim[] = {0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  21,
                                          22, 23, 28, 30, 34, 35, 36, 51, 52, 53, 54,
                                          60, 61, 62, 63, 68, 69, 70, 75, 76, 77};
  if (type == 10) return CellShape::kTet;
  if (type == 24) return CellShape::kTet10;
  if (type == 11 || type == 12) return CellShape::kHex;
  if (type == 13) return CellShape::kWedge;
  if (type == 14) return CellShape::kPyramid;
  if (std::find(std::begin(kOtherVolume), std::end(kOtherVolume), type) != std::end(kOtherVolume))
    return CellShape::kOtherVolume;
  if (std::find(std::begin(kLowerDim), std::end(kLowerDim), type) != std::end(kLowerDim))
    return CellShape::kLowerDim;
  return CellShape::kUnknown;
}

// The note both readers leave when they read `count` > 0 10-node tetrahedra as corners.
inline void NoteQuadraticVtkTets(uint64_t count, RawMesh& raw) {
  if (count > 0)
    raw.notes.push_back("read " + std::to_string(count) + " 10-node tetrahedra as their 4 corners");
}

}  // namespace xmpvo
