// SPDX-License-Identifier: Apache-2.0
// VisibilitySorter: one interface for every ordering method. Create() does the
// view-independent preprocessing once per mesh; Sort() orders the cells for one view and
// may be called concurrently for different views.
#pragma once

#include <memory>

#include "engine/mesh/tet_mesh.h"
#include "engine/mesh/topology.h"
#include "engine/sort/sort_types.h"

namespace xmpvo {

// What a sorter carries from one view to the next along a path (SortAlong); opaque.
class SortState {
 public:
  virtual ~SortState() = default;
};

class VisibilitySorter {
 public:
  virtual ~VisibilitySorter() = default;
  // The order of every tet for `view`, back to front, with the method's statistics.
  virtual SortResult Sort(const View& view) const = 0;
  // A state for SortAlong; null for methods that reuse nothing.
  virtual std::unique_ptr<SortState> NewState() const { return nullptr; }
  // Exactly Sort(view)'s order and counters, reusing what `state` (from NewState; null
  // allowed) kept from the views it served before, whichever they were: the order never
  // depends on them, only the time does (least when they are near `view`). A state serves one
  // sort at a time; different states may sort concurrently.
  virtual SortResult SortAlong(const View& view, SortState* state) const {
    (void)state;
    return Sort(view);
  }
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
