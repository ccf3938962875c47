// SPDX-License-Identifier: Apache-2.0
// Shared vocabulary of the visibility sorters: methods, parameters, the view, and what a
// sort returns. A visibility order lists cells back to front: if cell C obstructs C'
// along some ray from the eye, C' comes before C.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/geometry/camera.h"
#include "engine/util/status.h"

namespace xmpvo {

enum class SortMethod : uint8_t {
  kCentroid,  // centroid distance, radix sorted: fast, approximate (VTK's approach)
  kMpvo,      // Williams' MPVO: exact for convex connected acyclic meshes only
  kMpvonc,    // Williams' MPVONC heuristic for nonconvex meshes
  kXmpvo,     // MPVO + boundary arcs from grid hashing of the view plane: exact
  kBrute,     // MPVO + boundary arcs from every pair of non-hull boundary facets: reference
};

const char* SortMethodName(SortMethod m);
Result<SortMethod> ParseSortMethod(std::string_view name);  // error lists the methods
// True for the methods that claim an exact order for every acyclic mesh.
inline bool IsExactMethod(SortMethod m) {
  return m == SortMethod::kXmpvo || m == SortMethod::kBrute;
}

struct SortParams {
  SortMethod method = SortMethod::kXmpvo;
  uint32_t grid = 20;     // boxes per side of each view-plane grid (the paper's 20 x 20)
  bool adaptive = false;  // split boxes by facet count (k-d) instead of a fixed grid
  // With the grid, a box holding more facets than this is split 2 x 2, recursively (the
  // crowded boxes of graded meshes); 0: never.
  uint32_t box_limit = 1024;
};

// The viewpoint; with a camera the order need only be exact for rays inside its frustum.
struct View {
  Vec3 eye{0, 0, 0};
  std::optional<Camera> camera;
};

struct SortStats {
  uint64_t mpvo_arcs = 0;           // arcs across interior faces
  uint64_t boundary_arcs = 0;       // arcs between boundary cells across gaps and voids
  uint64_t facet_pairs_tested = 0;  // projected facet pairs given the exact overlap test
  uint64_t exact_fallbacks = 0;     // predicate calls the floating-point filter could not decide
  uint64_t undecided_pairs = 0;     // facet pairs that touch or intersect where they overlap
  uint32_t cycles = 0;              // strongly connected components of more than one cell
  uint32_t cycle_cells = 0;         // cells in them
  std::vector<uint32_t> cycle_example;  // one cycle: each cell must precede the next (tet indices)
  uint32_t skipped_cells = 0;           // outside the camera frustum, not compared
  uint32_t skipped_facets = 0;          // boundary facets outside the frustum
  // SortAlong: tet faces evaluated again (4 per tet whose mask the move may have changed,
  // inside the frustum); face_rebased = 1 on a state's first sort. 0 for Sort.
  uint64_t faces_rechecked = 0;
  uint32_t face_rebased = 0;
  uint32_t boxes = 0;           // view-plane boxes (all grids)
  uint32_t max_box_facets = 0;  // facets in the fullest box
  double sort_ms = 0;
  double faces_ms = 0;     // MPVO face classification (runs alongside the boundary phase)
  double boundary_ms = 0;  // boundary-facet comparisons (xmpvo, brute)
  double traverse_ms = 0;  // topological sort
};

struct SortResult {
  // Tet indices (TetMesh order), back to front; every tet exactly once.
  std::vector<uint32_t> order;
  SortStats stats;
};

}  // namespace xmpvo
