// SPDX-License-Identifier: Apache-2.0
#include "engine/mesh/topology.h"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <numeric>
#include <string>

#include "engine/geometry/convex_hull.h"
#include "engine/geometry/predicates.h"
#include "engine/util/parallel.h"

namespace xmpvo {

namespace {

uint32_t Find(std::vector<uint32_t>& parent, uint32_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// A face keyed by its two larger vertex indices, filed under its smallest.
struct FaceEntry {
  uint64_t key;   // (middle << 32) | largest
  uint32_t face;  // 4*t+k
  bool operator<(const FaceEntry& o) const { return key != o.key ? key < o.key : face < o.face; }
};

}  // namespace

Result<Topology> BuildTopology(const TetMesh& mesh) {
  const uint32_t nt = mesh.num_tets(), nv = mesh.num_vertices();
  const size_t nf = size_t(nt) * 4;
  Topology topo;
  topo.tet_neighbor.assign(nf, kNoCell);

  // Bucket every face under its smallest vertex (counting sort), then match equal keys
  // within each bucket: expected linear time, and buckets are small (~24 faces).
  auto sorted_face = [&](size_t f, uint32_t& a, uint64_t& key) {
    const auto v = FacetVertices(mesh, uint32_t(f));
    uint32_t x = v[0], y = v[1], z = v[2];
    if (x > y) std::swap(x, y);
    if (y > z) std::swap(y, z);
    if (x > y) std::swap(x, y);
    a = x;
    key = (uint64_t(y) << 32) | z;
  };
  std::vector<std::atomic<uint32_t>> count(size_t(nv) + 1);
  ParallelFor<size_t>(0, nf, 8192, [&](size_t f) {
    uint32_t a;
    uint64_t key;
    sorted_face(f, a, key);
    count[a + 1].fetch_add(1, std::memory_order_relaxed);
  });
  std::vector<uint32_t> start(size_t(nv) + 1, 0);
  for (uint32_t v = 0; v < nv; ++v)
    start[v + 1] = start[v] + count[v + 1].load(std::memory_order_relaxed);
  for (uint32_t v = 0; v <= nv; ++v) count[v].store(start[v], std::memory_order_relaxed);
  std::vector<FaceEntry> entries(nf);
  ParallelFor<size_t>(0, nf, 8192, [&](size_t f) {
    uint32_t a;
    uint64_t key;
    sorted_face(f, a, key);
    entries[count[a].fetch_add(1, std::memory_order_relaxed)] = {key, uint32_t(f)};
  });

  // The first non-manifold face found (smallest vertex bucket), for the message.
  std::atomic<uint32_t> bad_bucket{kNoCell};
  ParallelForChunks<uint32_t>(0, nv, 1024, [&](uint32_t lo, uint32_t hi) {
    for (uint32_t v = lo; v < hi; ++v) {
      FaceEntry* b = entries.data() + start[v];
      FaceEntry* e = entries.data() + start[v + 1];
      std::sort(b, e);  // by key, then face: deterministic whatever the fill order
      for (FaceEntry* i = b; i < e;) {
        FaceEntry* j = i + 1;
        while (j < e && j->key == i->key) ++j;
        if (j - i == 2) {
          topo.tet_neighbor[i->face] = i[1].face >> 2;
          topo.tet_neighbor[i[1].face] = i->face >> 2;
        } else if (j - i > 2) {
          uint32_t cur = bad_bucket.load();
          while (v < cur && !bad_bucket.compare_exchange_weak(cur, v)) {
          }
        }
        i = j;
      }
    }
  });

  if (bad_bucket.load() != kNoCell) {
    const uint32_t v = bad_bucket.load();
    const FaceEntry* b = entries.data() + start[v];
    const FaceEntry* e = entries.data() + start[v + 1];
    for (const FaceEntry* i = b; i < e;) {
      const FaceEntry* j = i + 1;
      while (j < e && j->key == i->key) ++j;
      if (j - i > 2) {
        std::string cells;
        for (const FaceEntry* k = i; k < j; ++k)
          cells += (k == i ? "" : ", ") + std::to_string(mesh.tet_input[k->face >> 2]);
        return Status::Error(mesh.source + ": non-manifold mesh: the face with vertices " +
                             std::to_string(v) + ", " + std::to_string(i->key >> 32) + ", " +
                             std::to_string(i->key & 0xFFFFFFFFu) + " (0-based) is shared by " +
                             std::to_string(j - i) + " cells (input indices " + cells +
                             "); a face may belong to at most two cells. Remove duplicated or "
                             "overlapping cells.");
      }
      i = j;
    }
  }

  // Interior faces once each, boundary facets, components.
  std::vector<uint32_t> parent(nt);
  std::iota(parent.begin(), parent.end(), 0u);
  topo.has_neighbor.assign(nt, 0);
  for (uint32_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 4; ++k) {
      const uint32_t s = topo.tet_neighbor[4 * size_t(t) + k];
      topo.has_neighbor[t] = uint8_t(topo.has_neighbor[t] | uint32_t(s != kNoCell) << k);
      if (s == kNoCell) {
        topo.boundary_facets.push_back(4 * t + k);
      } else if (t < s) {
        topo.interior_faces.push_back(4 * t + k);
        const uint32_t rt = Find(parent, t), rs = Find(parent, s);
        if (rt != rs) parent[std::max(rt, rs)] = std::min(rt, rs);
      }
    }
  }
  // Two cells on the same side of their shared face overlap (a tangled mesh): no
  // visibility order exists and the face arcs would contradict each other, so refuse it.
  std::atomic<size_t> folded{SIZE_MAX};
  ParallelFor<size_t>(0, topo.interior_faces.size(), 4096, [&](size_t i) {
    const uint32_t f = topo.interior_faces[i];
    const uint32_t s = topo.tet_neighbor[f];
    const auto v = FacetVertices(mesh, f);
    const uint32_t* c = mesh.tet(s);
    uint32_t opposite = c[0];
    for (int j = 0; j < 4; ++j)
      if (c[j] != v[0] && c[j] != v[1] && c[j] != v[2]) opposite = c[j];
    // The face's vertices turn so that (b-a) x (c-a) points out of t, towards s.
    if (Orient3d(mesh.position(v[0]), mesh.position(v[1]), mesh.position(v[2]),
                 mesh.position(opposite)) <= 0) {
      size_t cur = folded.load(std::memory_order_relaxed);
      while (i < cur && !folded.compare_exchange_weak(cur, i, std::memory_order_relaxed)) {
      }
    }
  });
  if (const size_t i = folded.load(); i != SIZE_MAX) {
    const uint32_t f = topo.interior_faces[i];
    return Status::Error(mesh.source + ": tangled mesh: cells " +
                         std::to_string(mesh.tet_input[f >> 2]) + " and " +
                         std::to_string(mesh.tet_input[topo.tet_neighbor[f]]) +
                         " (input indices) lie on the same side of their shared face, so they "
                         "overlap; untangle the mesh (e.g. fix the moved vertices)");
  }

  topo.component.resize(nt);
  std::vector<uint32_t> label(nt, kNoCell);
  for (uint32_t t = 0; t < nt; ++t) {
    const uint32_t r = Find(parent, t);
    if (label[r] == kNoCell) label[r] = topo.num_components++;
    topo.component[t] = label[r];
  }

  // Hull classification of the boundary facets, with exact predicates.
  std::vector<uint32_t> tris;
  tris.reserve(topo.boundary_facets.size() * 3);
  for (uint32_t f : topo.boundary_facets) {
    const auto v = FacetVertices(mesh, f);
    tris.insert(tris.end(), v.begin(), v.end());
  }
  topo.boundary_on_hull =
      TrianglesOnConvexHull(mesh.positions.data(), tris.data(), topo.boundary_facets.size());
  topo.num_hull_facets =
      uint32_t(std::count(topo.boundary_on_hull.begin(), topo.boundary_on_hull.end(), uint8_t(1)));
  return topo;
}

}  // namespace xmpvo
