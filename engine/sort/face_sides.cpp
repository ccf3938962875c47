// SPDX-License-Identifier: Apache-2.0
#include "engine/sort/face_sides.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>

#include "engine/geometry/predicates.h"
#include "engine/util/check.h"
#include "engine/util/parallel.h"

namespace xmpvo {

namespace {

// Bits set in a nibble (std::popcount is a library call without -mpopcnt).
constexpr uint8_t kBits[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};

constexpr uint32_t kBatch = kFaceSideLanes;

}  // namespace

TetBlockBounds MakeTetBlockBounds(const TetMesh& mesh) {
  const uint32_t nt = mesh.num_tets();
  const uint32_t nb = (nt + TetBlockBounds::kBlock - 1) / TetBlockBounds::kBlock;
  TetBlockBounds b;
  b.lo.resize(3 * size_t(nb));
  b.hi.resize(3 * size_t(nb));
  ParallelFor<uint32_t>(0, nb, 64, [&](uint32_t k) {
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    const uint32_t end = std::min(nt, (k + 1) * TetBlockBounds::kBlock);
    for (uint32_t t = k * TetBlockBounds::kBlock; t < end; ++t)
      for (int i = 0; i < 4; ++i)
        for (int c = 0; c < 3; ++c) {
          const double x = mesh.position(mesh.tet(t)[i])[c];
          lo[c] = std::min(lo[c], x);
          hi[c] = std::max(hi[c], x);
        }
    for (int c = 0; c < 3; ++c) b.lo[3 * size_t(k) + c] = lo[c], b.hi[3 * size_t(k) + c] = hi[c];
  });
  return b;
}

uint32_t CellsInFrustum(const TetMesh& mesh, const Camera& camera, std::vector<uint8_t>& visible,
                        const TetBlockBounds* blocks) {
  const uint32_t nv = mesh.num_vertices(), nt = mesh.num_tets();
  CameraFrame f;
  if (!MakeCameraFrame(camera, f)) {
    visible.assign(nt, 1);
    return 0;
  }
  visible.resize(nt);
  const Vec3 side[4] = {
      Sub(Scale(f.forward, f.tan_half_x), f.right), Add(Scale(f.forward, f.tan_half_x), f.right),
      Sub(Scale(f.forward, f.tan_half_y), f.up), Add(Scale(f.forward, f.tan_half_y), f.up)};
  // The planes' margin factors, once per view (not four square roots per vertex).
  double widen[4];
  for (int j = 0; j < 4; ++j) widen[j] = 1.0 + Length(side[j]);
  // Bit j per vertex: clearly outside side plane j (margin far above the rounding).
  // Computed on first use: with `blocks`, the vertices of blocks found outside are never
  // needed. Threads may compute a vertex twice; they store the same byte (relaxed).
  constexpr uint8_t kUnknown = 0xFF;
  std::vector<uint8_t> out(nv, kUnknown);
  auto vertex_bits = [&](uint32_t v) {
    std::atomic_ref<uint8_t> slot(out[v]);
    uint8_t bits = slot.load(std::memory_order_relaxed);
    if (bits != kUnknown) return bits;
    const Vec3 q = Sub({mesh.position(v)[0], mesh.position(v)[1], mesh.position(v)[2]}, camera.eye);
    const double margin = 1e-9 * (std::abs(q[0]) + std::abs(q[1]) + std::abs(q[2]));
    bits = 0;
    for (int j = 0; j < 4; ++j)
      if (Dot(side[j], q) < -margin * widen[j]) bits = uint8_t(bits | (1u << j));
    slot.store(bits, std::memory_order_relaxed);
    return bits;
  };
  // A block's value without reading its cells: 0 when its box lies clearly outside some
  // side plane j (every vertex in it gets bit j above), 2 when clearly inside all four (no
  // vertex gets a bit, so every cell is 2), else 1 (its cells are classified one by one).
  // Outside plane j: the box's corner farthest inside has the largest exact distance; the
  // per-vertex margins are at most m (rounding is monotone, so no vertex's |q|_1 or margin
  // exceeds the box's), and asking for twice m leaves m - 10 eps |side| M (M >= |q|_1) for
  // the two dot products' rounding, far more than they can take. Inside plane j: the same
  // with the corner farthest outside, which has the smallest exact distance.
  auto block_value = [&](uint32_t k) {
    const double* lo = &blocks->lo[3 * size_t(k)];
    const double* hi = &blocks->hi[3 * size_t(k)];
    double extent = 0;  // M: the largest |q|_1 of a point of the box
    for (int c = 0; c < 3; ++c)
      extent += std::max(std::abs(lo[c] - camera.eye[c]), std::abs(hi[c] - camera.eye[c]));
    bool inside = true;
    for (int j = 0; j < 4; ++j) {
      const double m = 1e-9 * extent * widen[j];
      if (!(m > 1e-280)) {
        inside = false;
        continue;
      }
      Vec3 far, near;  // the corners farthest inside and farthest outside plane j
      for (int c = 0; c < 3; ++c) {
        far[c] = (side[j][c] > 0 ? hi[c] : lo[c]) - camera.eye[c];
        near[c] = (side[j][c] > 0 ? lo[c] : hi[c]) - camera.eye[c];
      }
      if (Dot(side[j], far) < -2 * m) return 0;
      if (!(Dot(side[j], near) > 2 * m)) inside = false;
    }
    return inside ? 2 : 1;
  };
  auto classify = [&](uint32_t lo, uint32_t hi) {
    uint32_t hidden = 0;
    for (uint32_t t = lo; t < hi; ++t) {
      const uint32_t* c = mesh.tet(t);
      const uint8_t o0 = vertex_bits(c[0]), o1 = vertex_bits(c[1]), o2 = vertex_bits(c[2]),
                    o3 = vertex_bits(c[3]);
      uint8_t vis = 1;
      if (o0 & o1 & o2 & o3) {
        vis = 0;
        ++hidden;
      } else if (!((o1 & o2 & o3) | (o0 & o2 & o3) | (o0 & o1 & o3) | (o0 & o1 & o2))) {
        // No face has its three vertices outside one plane: every neighbour, which shares
        // a face, is visible too (the face classification then reads no neighbours).
        vis = 2;
      }
      visible[t] = vis;
    }
    return hidden;
  };
  if (!blocks) return ParallelSum<uint32_t, uint32_t>(0, nt, 4096, classify);
  constexpr uint32_t kBlock = TetBlockBounds::kBlock;
  XMPVO_CHECK_EQ(blocks->lo.size(), 3 * size_t((nt + kBlock - 1) / kBlock));
  return ParallelSum<uint32_t, uint32_t>(0, uint32_t(blocks->lo.size() / 3), 64,
                                         [&](uint32_t b0, uint32_t b1) {
    uint32_t hidden = 0;
    for (uint32_t k = b0; k < b1; ++k) {
      const uint32_t lo = k * kBlock, hi = std::min(nt, lo + kBlock);
      const int value = block_value(k);
      if (value == 1) {
        hidden += classify(lo, hi);
      } else {
        std::fill(visible.begin() + lo, visible.begin() + hi, uint8_t(value));
        if (value == 0) hidden += hi - lo;
      }
    }
    return hidden;
  });
}

uint64_t ClassifyFaces(const TetMesh& mesh, const Topology& topo, const Vec3& eye,
                       std::vector<uint8_t>& masks, uint64_t& exact_fallbacks,
                       const std::vector<uint8_t>* visible) {
  const uint32_t nt = mesh.num_tets();
  struct Counts {
    uint64_t arcs = 0, exact = 0;
    Counts operator+(const Counts& o) const { return {arcs + o.arcs, exact + o.exact}; }
  };
  // Each tet evaluates its own four faces (so every interior face twice, once from each
  // side) without branches on the outcome; the two sides agree because each sign is
  // exact. Evaluating each face once and mirroring the answer branched on the neighbour's
  // index and the sign, which a mesh in Hilbert order makes unpredictable: several times
  // slower. Batches of kBatch tets then split the work into a gather of eye-relative
  // vertices, the determinants vectorized across tets, and a mask assembly that reads
  // has_neighbor instead of the large neighbour array: faster again on generated and file
  // meshes, same masks (figures: docs/design-notes.md).
  XMPVO_CHECK_EQ(topo.has_neighbor.size(), size_t(nt));  // a Topology from BuildTopology
  masks.resize(nt);
  const Counts total = ParallelSum<Counts, uint32_t>(0, nt, 2048, [&](uint32_t lo, uint32_t hi) {
    Counts c;
    FaceSideBatch b;
    for (uint32_t t0 = lo; t0 < hi; t0 += kBatch) {
      const uint32_t m = std::min<uint32_t>(kBatch, hi - t0);
      if (visible) {
        // A batch outside the frustum has no arcs: skip its determinants (the cells of a
        // mesh in spatial order leave the frustum in runs).
        bool any = false;
        for (uint32_t l = 0; l < m; ++l) any |= (*visible)[t0 + l] != 0;
        if (!any) {
          std::fill(masks.begin() + t0, masks.begin() + t0 + m, uint8_t(0));
          continue;
        }
      }
      for (uint32_t l = 0; l < m; ++l) {
        const uint32_t* v = mesh.tet(t0 + l);
        for (int i = 0; i < 4; ++i) {
          const double* p = mesh.position(v[i]);
          for (int k = 0; k < 3; ++k) b.q[i][k][l] = p[k] - eye[k];
        }
      }
      for (uint32_t l = m; l < kBatch; ++l)
        for (int i = 0; i < 4; ++i)
          for (int k = 0; k < 3; ++k) b.q[i][k][l] = 0;
      FilterFaceSides(b);
      for (uint32_t l = 0; l < m; ++l) {
        const uint32_t t = t0 + l;
        if (visible && !(*visible)[t]) {
          masks[t] = 0;
          continue;
        }
        uint32_t present = topo.has_neighbor[t];  // faces with a (visible) neighbour
        if (visible && (*visible)[t] != 2) {
          const uint32_t* nb = &topo.tet_neighbor[4 * size_t(t)];
          for (int k = 0; k < 4; ++k)
            if (nb[k] != kNoCell && !(*visible)[nb[k]]) present &= ~(1u << k);
        }
        const uint32_t bits = uint32_t(b.bits[l]);
        uint32_t mask = bits & (present | present << 4);
        for (uint32_t unsure = (bits >> 8) & present; unsure; unsure &= unsure - 1) {
          const int k = std::countr_zero(unsure);
          ++c.exact;
          const uint32_t* v = mesh.tet(t);
          // Orient3d(face, eye) > 0 when the eye is on the face's outer side.
          const int side =
              Orient3d(mesh.position(v[kTetFace[k][0]]), mesh.position(v[kTetFace[k][1]]),
                       mesh.position(v[kTetFace[k][2]]), eye.data());
          mask |= (uint32_t(side > 0) << (4 + k)) | (uint32_t(side < 0) << k);
        }
        // Neighbour on the eye's side: in front (bit 4 + k); on the other: behind (bit k).
        masks[t] = uint8_t(mask);
        c.arcs += kBits[mask & 15] + kBits[mask >> 4];  // every arc seen from both of its cells
      }
    }
    return c;
  });
  exact_fallbacks += total.exact;
  return total.arcs / 2;
}

}  // namespace xmpvo
