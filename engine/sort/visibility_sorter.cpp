// SPDX-License-Identifier: Apache-2.0
#include "engine/sort/visibility_sorter.h"

#include "engine/sort/sorters.h"
#include "engine/util/check.h"
#include "engine/util/timer.h"

namespace xmpvo {

std::unique_ptr<VisibilitySorter> MakeSorter(const TetMesh& mesh, const Topology& topo,
                                             const SortParams& params) {
  // Callers validate user values (--grid, a job's sort.grid: 1 to 4096, exit 2 otherwise);
  // a grid of 0 would divide the view plane by zero.
  XMPVO_CHECK_GE(params.grid, 1u);
  Timer timer;
  std::unique_ptr<VisibilitySorter> sorter = params.method == SortMethod::kCentroid
                                                 ? MakeCentroidSorter(mesh)
                                                 : MakeMpvoFamilySorter(mesh, topo, params);
  sorter->preprocess_ms_ = timer.ms();
  return sorter;
}

}  // namespace xmpvo
