// SPDX-License-Identifier: Apache-2.0
// Topological sort of the behind relation: MPVO's arcs across interior faces (per-tet
// masks from ClassifyFaces) plus explicit extra arcs (XMPVO's boundary arcs), Kahn style.
// Deterministic: the result depends only on the relation, never on thread count.
#pragma once

#include <bit>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "engine/mesh/topology.h"
#include "engine/sort/sort_types.h"

namespace xmpvo {

// Arcs "first before second", stored only for the cells that have some (XMPVO's boundary
// arcs touch a few percent of the cells): bit c of `has` marks cell c, and its row is
// after[start[r] .. start[r+1]) with r = Rank(c), the number of marked cells below c.
// The traversal tests one bit per cell (128 KB for 1M cells, cache resident) instead of
// reading a 4 MB row index, which measurably shortens the xmpvo traversal of large meshes
// (docs/design-notes.md). Built from pairs by MakeArcRows (rows sorted, deduplicated).
struct ArcRows {
  std::vector<uint64_t> has;    // one bit per cell
  std::vector<uint32_t> rank;   // per word of `has`: marked cells in the words before it
  std::vector<uint32_t> start;  // per marked cell, plus one
  std::vector<uint32_t> after;
  uint64_t size() const { return after.size(); }
  bool Has(uint32_t c) const { return !has.empty() && (has[c >> 6] >> (c & 63)) & 1; }
  // For a marked cell: the index of its row.
  uint32_t Rank(uint32_t c) const {
    const uint64_t below = has[c >> 6] & ((uint64_t(1) << (c & 63)) - 1);
    return rank[c >> 6] + uint32_t(std::popcount(below));
  }
  // The cells that must come after c (empty when c has no row).
  template <class F>
  void ForEach(uint32_t c, const F& f) const {
    if (!Has(c)) return;
    const uint32_t r = Rank(c);
    for (uint32_t i = start[r], end = start[r + 1]; i < end; ++i) f(after[i]);
  }
};
ArcRows MakeArcRows(uint32_t num_cells, std::vector<std::pair<uint32_t, uint32_t>> arcs);

// Fills result.order and the cycle statistics. When several cells are ready, the last
// made ready first goes first (breadth-first; MPVO used depth-first, either is exact), or, when
// `depth` is given (MPVONC), the one with the largest depth. If the relation has a cycle, no exact
// order exists: the strongly connected components of the cells left are reported (stats.cycles,
// cycle_cells, one concrete cycle in cycle_example) and emitted in topological order of the
// components, each component's cells by decreasing centroid distance `depth_for_cycles` (the
// documented rule that breaks cycles). Every cell is emitted exactly once. `depth_for_cycles` is
// called only when a cycle is found.
void TopologicalOrder(const Topology& topo, const std::vector<uint8_t>& masks, const ArcRows& extra,
                      const std::vector<float>* depth,
                      const std::function<std::vector<float>()>& depth_for_cycles,
                      SortResult& result);

// The same traversal in two phases, so that most of it can run while the extra arcs are
// still being found: Begin follows the face arcs alone, holding back the `gated` cells
// (every cell an extra arc may lead to; XMPVO: the cells of back-facing non-hull facets),
// until no cell is ready; Finish counts the extra arcs whose source is not yet emitted,
// releases the gates and completes the order, cycles as above. The order is a linear
// extension of the whole relation, determined by it and the gated set alone (not the
// same one TopologicalOrder gives). On large meshes a good share of the cells is emitted
// by Begin, before the arcs are known (docs/design-notes.md).
class GatedTraversal {
 public:
  // `gated`: distinct cells, in increasing order. Fills `order` with the first phase.
  void Begin(const Topology& topo, const std::vector<uint8_t>& masks,
             const std::vector<uint32_t>& gated, std::vector<uint32_t>& order);
  // result.order must be the vector Begin filled. `extra`'s arcs must all lead to gated cells.
  void Finish(const Topology& topo, const std::vector<uint8_t>& masks, const ArcRows& extra,
              const std::function<std::vector<float>()>& depth_for_cycles, SortResult& result);

 private:
  std::vector<uint8_t> indeg_;
  std::vector<uint32_t> gated_;
};

}  // namespace xmpvo
