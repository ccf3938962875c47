// SPDX-License-Identifier: Apache-2.0
// VTK cell type numbers (vtkCellType.h) as xmpvo sees them. The legacy .vtk and the XML
// .vtu readers share this so that both classify and count cells the same way: tetrahedra
// (linear or 10-node), hexahedra, voxels, wedges, pyramids and prisms and their
// higher-order variants are read by their corners, every other known type is only counted.
#pragma once

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <string>

#include "engine/mesh/raw_mesh.h"

namespace xmpvo {

// One VTK cell type: its shape, and how many points a cell of it has (0: any number from
// its corners up, as Lagrange and Bezier cells). Higher-order cells list their corners
// first in the linear cell's order, so they are read by those.
struct VtkCellType {
  CellShape shape = CellShape::kUnknown;
  int nodes = 0;
  bool voxel = false;  // VTK 11: corners in x-fastest grid order, not around the faces
};

// VTK type number -> shape: 10/24/71/78 tetrahedra, 11 voxel, 12/25/29/33/72/79
// hexahedra, 13/26/31/32/73/80 wedges, 14/27/37/74/81 pyramids, 15/16 pentagonal and
// hexagonal prisms, other 3D types (42 polyhedron, ...), 0D-2D types, or unknown.
inline VtkCellType ClassifyVtkCell(int64_t type) {
  using S = CellShape;
  struct Entry {
    int64_t type;
    S shape;
    int nodes;
  };
  static constexpr Entry kRead[] = {
      {10, S::kTet, 4},     {24, S::kTet10, 10},  {71, S::kTet, 0},         {78, S::kTet, 0},
      {11, S::kHex, 8},     {12, S::kHex, 8},     {25, S::kHex, 20},        {29, S::kHex, 27},
      {33, S::kHex, 24},    {72, S::kHex, 0},     {79, S::kHex, 0},         {13, S::kWedge, 6},
      {26, S::kWedge, 15},  {31, S::kWedge, 12},  {32, S::kWedge, 18},      {73, S::kWedge, 0},
      {80, S::kWedge, 0},   {14, S::kPyramid, 5}, {27, S::kPyramid, 13},    {37, S::kPyramid, 19},
      {74, S::kPyramid, 0}, {81, S::kPyramid, 0}, {15, S::kPentaPrism, 10}, {16, S::kHexaPrism, 12},
  };
  static constexpr int64_t kOtherVolume[] = {41, 42, 55, 56, 64, 65, 66, 67};
  static constexpr int64_t kLowerDim[] = {0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  21,
                                          22, 23, 28, 30, 34, 35, 36, 51, 52, 53, 54,
                                          60, 61, 62, 63, 68, 69, 70, 75, 76, 77};
  for (const Entry& e : kRead)
    if (e.type == type) return {e.shape, e.nodes, type == 11};
  if (std::find(std::begin(kOtherVolume), std::end(kOtherVolume), type) != std::end(kOtherVolume))
    return {CellShape::kOtherVolume, 0};
  if (std::find(std::begin(kLowerDim), std::end(kLowerDim), type) != std::end(kLowerDim))
    return {CellShape::kLowerDim, 0};
  return {};
}

// Counts a VTK cell that is not read (42 is a polyhedron, said so in the refusal).
inline void CountSkippedVtkCell(int64_t type, CellShape shape, RawMesh& raw) {
  raw.CountSkipped(shape);
  if (type == 42) ++raw.polyhedra;
}

// Why a cell of type `ct` cannot have `size` points, or "" when it can.
inline std::string VtkCellSizeError(const VtkCellType& ct, int64_t type, int64_t size) {
  const int corners = CornerCount(ct.shape);
  if (ct.nodes ? size == ct.nodes : size >= corners) return {};
  const std::string name =
      ct.shape == CellShape::kTet10 ? "10-node tetrahedron" : CellShapeName(ct.shape);
  return "has type " + std::to_string(type) + " (" + name + ") but " + std::to_string(size) +
         " vertices; it needs " +
         (ct.nodes ? std::to_string(ct.nodes) : "at least " + std::to_string(corners));
}

// Position of corner k among a cell's points.
inline int VtkCornerPoint(const VtkCellType& ct, int k) {
  static constexpr int kVoxel[8] = {0, 1, 3, 2, 4, 5, 7, 6};
  return ct.voxel ? kVoxel[k] : k;
}

// The note both readers leave for cells of a higher order read by their corners.
inline void NoteHigherOrderVtkCells(uint64_t count, RawMesh& raw) {
  if (count > 0)
    raw.notes.push_back("read " + std::to_string(count) +
                        " higher-order cells (quadratic, Lagrange, ...) as their corners");
}

// The note both readers leave when they read `count` > 0 10-node tetrahedra as corners.
inline void NoteQuadraticVtkTets(uint64_t count, RawMesh& raw) {
  if (count > 0)
    raw.notes.push_back("read " + std::to_string(count) + " 10-node tetrahedra as their 4 corners");
}

}  // namespace xmpvo
