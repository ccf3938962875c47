// SPDX-License-Identifier: Apache-2.0
#include "engine/sort/face_sides.h"

#include <algorithm>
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

uint32_t CellsInFrustum(const TetMesh& mesh, const Camera& camera, std::vector<uint8_t>& visible) {
  const uint32_t nv = mesh.num_vertices(), nt = mesh.num_tets();
  visible.assign(nt, 1);
  CameraFrame f;
  if (!MakeCameraFrame(camera, f)) return 0;
  const Vec3 side[4] = {
      Sub(Scale(f.forward, f.tan_half_x), f.right), Add(Scale(f.forward, f.tan_half_x), f.right),
      Sub(Scale(f.forward, f.tan_half_y), f.up), Add(Scale(f.forward, f.tan_half_y), f.up)};
  // The planes' margin factors, once per view (not four square roots per vertex).
  double widen[4];
  for (int j = 0; j < 4; ++j) widen[j] = 1.0 + Length(side[j]);
  // Bit j per vertex: clearly outside side plane j (margin far above the rounding).
  std::vector<uint8_t> out(nv);
  ParallelFor<uint32_t>(0, nv, 4096, [&](uint32_t v) {
    const Vec3 q = Sub({mesh.position(v)[0], mesh.position(v)[1], mesh.position(v)[2]}, camera.eye);
    const double margin = 1e-9 * (std::abs(q[0]) + std::abs(q[1]) + std::abs(q[2]));
    uint8_t bits = 0;
    for (int j = 0; j < 4; ++j)
      if (Dot(side[j], q) < -margin * widen[j]) bits = uint8_t(bits | (1u << j));
    out[v] = bits;
  });
  return ParallelSum<uint32_t, uint32_t>(0, nt, 4096, [&](uint32_t lo, uint32_t hi) {
    uint32_t hidden = 0;
    for (uint32_t t = lo; t < hi; ++t) {
      const uint32_t* c = mesh.tet(t);
      const uint8_t o0 = out[c[0]], o1 = out[c[1]], o2 = out[c[2]], o3 = out[c[3]];
      if (o0 & o1 & o2 & o3) {
        visible[t] = 0;
        ++hidden;
      } else if (!((o1 & o2 & o3) | (o0 & o2 & o3) | (o0 & o1 & o3) | (o0 & o1 & o2))) {
        // No face has its three vertices outside one plane: every neighbour, which shares
        // a face, is visible too (the face classification then reads no neighbours).
        visible[t] = 2;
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
