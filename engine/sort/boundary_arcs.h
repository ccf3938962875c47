// SPDX-License-Identifier: Apache-2.0
// XMPVO's boundary arcs: relations between boundary cells that hide each other across
// gaps and voids, found by comparing projected non-hull boundary facets.
//
// A ray from the eye that leaves the mesh through a back-facing facet f of cell C and
// re-enters it through a front-facing facet g of cell D (with g farther) crosses a void:
// D is behind C, so D comes first. Every such pair of immediate neighbours has facets
// whose projections overlap, so comparing every back-facing facet with every
// front-facing one whose projection overlaps it finds them all; hull facets never
// witness such a pair and are skipped.
//
// The projections live on view planes: the camera's image plane (the order is then
// exact for rays inside its frustum); without a camera, one plane facing the facets when
// their bounding box lies well in front of the eye (every ray that meets them crosses
// it), else the six faces of a cube around the eye (every ray). Each plane is hashed into
// boxes (a fixed G x G grid, the paper's scheme, with its crowded boxes split 2 x 2, or an
// adaptive k-d split by facet count); boxes are independent oneTBB tasks, and their arcs are
// merged in box order, so the result does not depend on scheduling.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "engine/mesh/tet_mesh.h"
#include "engine/mesh/topology.h"
#include "engine/sort/sort_types.h"

namespace xmpvo {

enum class PairSearch { kGrid, kAdaptive, kBrute };

class BoundaryArcFinder {
 public:
  // View independent: the non-hull boundary facets. The mesh and topology must outlive it.
  BoundaryArcFinder(const TetMesh& mesh, const Topology& topo);

  // Per non-hull facet, exactly: +1 the eye sees its outer side, -1 its inner side, 0 edge-on.
  // With `visible` (CellsInFrustum's values for a camera at `eye`), the facets of cells
  // outside the frustum are kFacingOutside without a predicate: Find skips them for that
  // camera anyway (kGrid, kAdaptive; such a Facing is refused for kBrute and for other
  // views), so no arc involves them, and their cells need not wait for one (Targets).
  static constexpr int8_t kFacingOutside = 2;
  void Facing(const Vec3& eye, std::vector<int8_t>& facing,
              const std::vector<uint8_t>* visible = nullptr) const;

  // The cells an arc of Find may lead to: those of back-facing facets (increasing, distinct).
  std::vector<uint32_t> Targets(const std::vector<int8_t>& facing) const;

  // Appends arcs (first before second, tet indices; may repeat) for `view`, given its
  // Facing; adds to stats.facet_pairs_tested, undecided_pairs, boxes, max_box_facets and
  // skipped_facets. With kGrid, boxes holding more than `box_limit` facets (0: no limit)
  // are split 2 x 2 until they hold at most that, or splitting stops helping. `visible`:
  // CellsInFrustum's values for view.camera, if known (the facets of cells outside are
  // skipped without projecting them; the same arcs and counters).
  void Find(const View& view, const std::vector<int8_t>& facing, PairSearch search, uint32_t grid,
            std::vector<std::pair<uint32_t, uint32_t>>& arcs, SortStats& stats,
            uint32_t box_limit = SortParams{}.box_limit,
            const std::vector<uint8_t>* visible = nullptr) const;

  uint32_t num_facets() const { return uint32_t(facets_.size()); }

 private:
  const TetMesh& mesh_;
  std::vector<uint32_t> facets_;    // non-hull boundary facets, 4*t+k
  Vec3 lo_{0, 0, 0}, hi_{0, 0, 0};  // bounding box of their vertices
};

}  // namespace xmpvo
