// SPDX-License-Identifier: Apache-2.0
// MPVO and the methods built on it: mpvo (face arcs only), mpvonc (face arcs, ready cells
// released farthest first), xmpvo (face arcs plus boundary arcs from view-plane boxes) and
// brute (boundary arcs from every facet pair).
#include <memory>


#include "engine/geometry/predicates.h"
#include "engine/sort/boundary_arcs.h"
#include "engine/sort/face_coherence.h"
#include "engine/sort/face_sides.h"
#include "engine/sort/sorters.h"
#include "engine/sort/topological_order.h"
#include "engine/util/parallel.h"
#include "engine/util/timer.h"

namespace xmpvo {

namespace {

class MpvoFamilySorter final : public VisibilitySorter {
 public:
  MpvoFamilySorter(const TetMesh& mesh, const Topology& topo, const SortParams& params)
      : mesh_(mesh), topo_(topo), params_(params), centroids_(mesh),
        blocks_(MakeTetBlockBounds(mesh)) {
    if (IsExactMethod(params.method)) boundary_ = std::make_unique<BoundaryArcFinder>(mesh, topo);
  }

  SortResult Sort(const View& view) const override { return SortWith(view, nullptr); }

  std::unique_ptr<SortState> NewState() const override {
    return std::make_unique<State>(mesh_, topo_);
  }

  SortResult SortAlong(const View& view, SortState* state) const override {
    return SortWith(view, state ? &static_cast<State*>(state)->faces : nullptr);
  }

 private:
  struct State final : SortState {
    State(const TetMesh& mesh, const Topology& topo) : faces(mesh, topo) {}
    FaceCoherence faces;
  };

  // With `coherence`, the faces are classified through it (the same masks).
  SortResult SortWith(const View& view, FaceCoherence* coherence) const {
    Timer timer;
    SortResult result;
    // This sort's exact fallbacks, wherever its chunks run (work_counters.h).
    WorkCounters counters;
    RunCounted(&counters, [&] { SortCounted(view, coherence, result); });
    result.stats.exact_fallbacks = counters.exact_fallbacks.load(std::memory_order_relaxed);
    result.stats.sort_ms = timer.ms();
    return result;
  }

 private:
  void SortCounted(const View& view, FaceCoherence* coherence, SortResult& result) const {
    SortStats& stats = result.stats;
    std::vector<uint8_t> masks;
    uint64_t face_fallbacks = 0;
    // With a camera, cells outside its frustum are not modelled: no ray of the frame meets
    // them, so they take no arcs and may go anywhere in the order.
    std::vector<uint8_t> visible;
    if (view.camera) stats.skipped_cells = CellsInFrustum(mesh_, *view.camera, visible, &blocks_);
    // The face classification and the boundary phase are independent: run together, each
    // fills the other's idle core in its serial stretches (box building, merging), which
    // shortens the sort a little (docs/design-notes.md). Their phase times then overlap.
    // Each writes its own fields of `stats` (distinct members: no race).
    // With boundary arcs, the traversal starts as soon as the faces are classified
    // (GatedTraversal: the cells boundary arcs may lead to wait), on the faces' thread while
    // the boundary phase runs on the others; it finishes once the arcs are known.
    std::vector<std::pair<uint32_t, uint32_t>> arcs;
    std::vector<int8_t> facing;
    std::vector<uint32_t> targets;
    if (boundary_) {
      // Cells outside the frustum take no boundary arcs (Find skips their facets when the
      // camera is at the eye), so their facets' facing is not needed, and they are not gated:
      // a different order than gating them, as exact (every arc is between visible cells).
      // (brute, the reference, compares every facet.)
      const bool skip_outside = view.camera && view.camera->eye == view.eye &&
                                params_.method != SortMethod::kBrute;
      boundary_->Facing(view.eye, facing, skip_outside ? &visible : nullptr);
      targets = boundary_->Targets(facing);
    }
    GatedTraversal gated;
    double begin_ms = 0;
    auto faces = [&] {
      Timer t;
      const std::vector<uint8_t>* in_frustum = view.camera ? &visible : nullptr;
      if (coherence) {
        const bool had_base = coherence->has_base();
        const Vec3 base = coherence->base_eye();
        stats.mpvo_arcs =
            coherence->Classify(view.eye, in_frustum, masks, face_fallbacks, stats.faces_rechecked);
        stats.face_rebased = !had_base || coherence->base_eye() != base;
      } else {
        stats.mpvo_arcs = ClassifyFaces(mesh_, topo_, view.eye, masks, face_fallbacks, in_frustum);
      }
      stats.faces_ms = t.ms();
      if (boundary_) {
        Timer b;
        gated.Begin(topo_, masks, targets, result.order);
        begin_ms = b.ms();
      }
    };
    auto boundary = [&] {
      if (!boundary_) return;
      Timer t;
      const PairSearch search = params_.method == SortMethod::kBrute ? PairSearch::kBrute
                                : params_.adaptive                   ? PairSearch::kAdaptive
                                                                     : PairSearch::kGrid;
      boundary_->Find(view, facing, search, params_.grid, arcs, stats, params_.box_limit,
                      view.camera ? &visible : nullptr);
      stats.boundary_ms = t.ms();
    };
    ParallelInvoke(faces, boundary);
    Timer traverse;
    const ArcRows rows = MakeArcRows(mesh_.num_tets(), std::move(arcs));
    stats.boundary_arcs = rows.size();
    auto distances = [&] {
      std::vector<float> d;
      centroids_.SquaredDistances(view.eye, d);
      return d;
    };
    if (boundary_) {
      gated.Finish(topo_, masks, rows, distances, result);
    } else if (params_.method == SortMethod::kMpvonc) {
      const std::vector<float> depth = distances();
      TopologicalOrder(topo_, masks, rows, &depth, distances, result);
    } else {
      TopologicalOrder(topo_, masks, rows, nullptr, distances, result);
    }
    // Both phases of the traversal (the first overlaps the boundary phase).
    stats.traverse_ms = begin_ms + traverse.ms();
  }

  const TetMesh& mesh_;
  const Topology& topo_;
  SortParams params_;
  Centroids centroids_;
  TetBlockBounds blocks_;  // for CellsInFrustum
  std::unique_ptr<BoundaryArcFinder> boundary_;
};

}  // namespace

std::unique_ptr<VisibilitySorter> MakeMpvoFamilySorter(const TetMesh& mesh, const Topology& topo,
                                                       const SortParams& params) {
  return std::make_unique<MpvoFamilySorter>(mesh, topo, params);
}

}  // namespace xmpvo
