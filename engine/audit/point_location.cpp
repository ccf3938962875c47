// SPDX-License-Identifier: Apache-2.0
#include "engine/audit/point_location.h"

#include <algorithm>
#include <mutex>

#include "engine/geometry/predicates.h"
#include "engine/mesh/topology.h"
#include "engine/util/parallel.h"

namespace xmpvo {

std::vector<LocatedCell> LocatePoint(const TetMesh& m, const Vec3& p) {
  std::vector<LocatedCell> found;
  std::mutex found_mu;
  ParallelForChunks<uint32_t>(0, m.num_tets(), 16384, [&](uint32_t lo, uint32_t hi) {
    std::vector<LocatedCell> local;
    for (uint32_t t = lo; t < hi; ++t) {
      const uint32_t* v = m.tet(t);
      bool inside = true;
      for (int k = 0; k < 3 && inside; ++k) {
        const double a = m.position(v[0])[k], b = m.position(v[1])[k], c = m.position(v[2])[k],
                     e = m.position(v[3])[k];
        inside = p[k] >= std::min({a, b, c, e}) && p[k] <= std::max({a, b, c, e});
      }
      uint8_t on = 0;
      for (int f = 0; f < 4 && inside; ++f) {
        const auto& lf = kTetFace[f];
        const int o =
            Orient3d(m.position(v[lf[0]]), m.position(v[lf[1]]), m.position(v[lf[2]]), p.data());
        inside = o <= 0;
        if (o == 0) on |= uint8_t(1u << f);
      }
      if (inside) local.push_back({t, on});
    }
    if (!local.empty()) {
      std::lock_guard<std::mutex> lock(found_mu);
      found.insert(found.end(), local.begin(), local.end());
    }
  });
  std::sort(found.begin(), found.end(),
            [](const LocatedCell& a, const LocatedCell& b) { return a.tet < b.tet; });
  return found;
}

}  // namespace xmpvo
