// VisibilitySorter: one interface for every ordering method. Create() does the
// view-independent preprocessing once per mesh; Sort() orders the cells for one view and
// may be called concurrently for different views.
#pragma once

#include <memory>

#include "engine/mesh/tet_mesh.h"
#include "engine/mesh/topology.h"
#include "engine/sort/sort_types.h"

namespace xmpvo {

class VisibilitySorter {
 public:
  virtual ~VisibilitySorter() = default;
  // The order of every tet for `view`, back to front, with the method's statistics.
  virtual SortResult Sort(const View& view) const = 0;
  double preprocess_ms() const { return preprocess_ms_; }

 private:
  friend std::unique_ptr<VisibilitySorter> MakeSorter(const TetMesh&, const Topology&,
                                                      const SortParams&);
  double preprocess_ms_ = 0;
};

// The mesh and topology must outlive the sorter. Parameters must be valid: grid >= 1
// (CHECKed; user-facing readers refuse other values with exit 2).
std::unique_ptr<VisibilitySorter> MakeSorter(const TetMesh& mesh, const Topology& topo,
                                             const SortParams& params);

// Cell centroids relative to `origin`, in float: what the centroid sorter and the
// cycle-breaking rule measure distances with.
struct Centroids {
  Vec3 origin{0, 0, 0};
  std::vector<float> xyz;  // 3 per tet
  explicit Centroids(const TetMesh& mesh);
  // Squared distances from `eye` per tet, into `out`.
  void SquaredDistances(const Vec3& eye, std::vector<float>& out) const;
};

}  // namespace xmpvo
