#include "engine/sort/visibility_sorter.h"

#include "engine/sort/sorters.h"
#include "engine/util/timer.h"

namespace xmpvo {

std::unique_ptr<VisibilitySorter> MakeSorter(const TetMesh& mesh, const Topology& topo,
                                             const SortParams& params) {
  Timer timer;
  std::unique_ptr<VisibilitySorter> sorter = params.method == SortMethod::kCentroid
                                                 ? MakeCentroidSorter(mesh)
                                                 : MakeMpvoFamilySorter(mesh, topo, params);
  sorter->preprocess_ms_ = timer.ms();
  return sorter;
}

}  // namespace xmpvo
