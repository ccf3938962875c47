// Topological sort of the behind relation: MPVO's arcs across interior faces (per-tet
// masks from ClassifyFaces) plus explicit extra arcs (XMPVO's boundary arcs), Kahn style.
// Deterministic: the result depends only on the relation, never on thread count.
#pragma once

#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "engine/mesh/topology.h"
#include "engine/sort/sort_types.h"

namespace xmpvo {

// Arcs "first before second" in compressed rows: after[start[a] .. start[a+1]) are the
// cells that must come after a. Built from pairs by MakeArcRows (sorted, deduplicated).
struct ArcRows {
  std::vector<uint32_t> start;
  std::vector<uint32_t> after;
  uint64_t size() const { return after.size(); }
};
ArcRows MakeArcRows(uint32_t num_cells, std::vector<std::pair<uint32_t, uint32_t>> arcs);

// Fills result.order and the cycle statistics. When several cells are ready, the last
// made ready goes first (depth-first, as MPVO's traversal), or, when `depth` is given
// (MPVONC), the one with the largest depth. If the relation has a cycle, no exact order
// exists: the strongly connected components of the cells left are reported
// (stats.cycles, cycle_cells, one concrete cycle in cycle_example) and emitted in
// topological order of the components, each component's cells by decreasing centroid
// distance `depth_for_cycles` (the documented rule that breaks cycles). Every cell is
// emitted exactly once.
// `depth_for_cycles` is called only when a cycle is found.
void TopologicalOrder(const Topology& topo, const std::vector<uint8_t>& masks, const ArcRows& extra,
                      const std::vector<float>* depth,
                      const std::function<std::vector<float>()>& depth_for_cycles,
                      SortResult& result);

}  // namespace xmpvo
