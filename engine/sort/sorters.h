// SPDX-License-Identifier: Apache-2.0
// Factories of the concrete sorters, for visibility_sorter.cpp. Private to engine/sort/.
#pragma once

#include <memory>

#include "engine/sort/visibility_sorter.h"

namespace xmpvo {

std::unique_ptr<VisibilitySorter> MakeCentroidSorter(const TetMesh& mesh);
// mpvo, mpvonc, xmpvo and brute: MPVO's face arcs, plus boundary arcs for xmpvo/brute.
std::unique_ptr<VisibilitySorter> MakeMpvoFamilySorter(const TetMesh& mesh, const Topology& topo,
                                                       const SortParams& params);

}  // namespace xmpvo
