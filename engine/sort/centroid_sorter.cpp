// SPDX-License-Identifier: Apache-2.0
// The centroid baseline and the shared centroid table.
#include <algorithm>
#include <limits>

#include "engine/sort/radix_sort.h"
#include "engine/sort/sorters.h"
#include "engine/sort/visibility_sorter.h"
#include "engine/util/parallel.h"
#include "engine/util/timer.h"

namespace xmpvo {

Centroids::Centroids(const TetMesh& mesh) {
  // Relative to the bounding-box centre, so float keeps its precision for meshes far
  // from the origin.
  const BoundingBox box = VertexBounds(mesh);
  origin = Scale(Add(box.lo, box.hi), 0.5);
  xyz.resize(size_t(mesh.num_tets()) * 3);
  ParallelFor<uint32_t>(0, mesh.num_tets(), 4096, [&](uint32_t t) {
    const uint32_t* c = mesh.tet(t);
    for (int k = 0; k < 3; ++k)
      xyz[3 * size_t(t) + k] = float(0.25 * (mesh.position(c[0])[k] + mesh.position(c[1])[k] +
                                             mesh.position(c[2])[k] + mesh.position(c[3])[k]) -
                                     origin[k]);
  });
}

void Centroids::SquaredDistances(const Vec3& eye, std::vector<float>& out) const {
  const size_t n = xyz.size() / 3;
  out.resize(n);
  const float ex = float(eye[0] - origin[0]), ey = float(eye[1] - origin[1]),
              ez = float(eye[2] - origin[2]);
  ParallelForChunks<size_t>(0, n, 16384, [&](size_t lo, size_t hi) {
    for (size_t t = lo; t < hi; ++t) {
      const float dx = xyz[3 * t] - ex, dy = xyz[3 * t + 1] - ey, dz = xyz[3 * t + 2] - ez;
      out[t] = dx * dx + dy * dy + dz * dz;
    }
  });
}

namespace {

class CentroidSorter final : public VisibilitySorter {
 public:
  explicit CentroidSorter(const TetMesh& mesh) : centroids_(mesh) {}

  SortResult Sort(const View& view) const override {
    Timer timer;
    std::vector<float> dist;
    centroids_.SquaredDistances(view.eye, dist);
    // Farthest first: sort ascending by the complemented key; stable, ties by index.
    std::vector<uint32_t> keys(dist.size());
    SortResult result;
    result.order.resize(dist.size());
    ParallelFor<size_t>(0, dist.size(), 16384, [&](size_t t) {
      keys[t] = ~FloatKey(dist[t]);
      result.order[t] = uint32_t(t);
    });
    RadixSortPairs(keys, result.order);
    result.stats.sort_ms = timer.ms();
    return result;
  }

 private:
  Centroids centroids_;
};

}  // namespace

std::unique_ptr<VisibilitySorter> MakeCentroidSorter(const TetMesh& mesh) {
  return std::make_unique<CentroidSorter>(mesh);
}

}  // namespace xmpvo
