// SPDX-License-Identifier: Apache-2.0
#include "engine/sort/face_coherence.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "engine/geometry/predicates.h"
#include "engine/sort/face_sides.h"
#include "engine/util/check.h"
#include "engine/util/parallel.h"

namespace xmpvo {

namespace {

// Bits set in a nibble (std::popcount is a library call without -mpopcnt).
constexpr uint8_t kBits[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};

constexpr uint32_t kBatch = kFaceSideLanes;

// The largest float not above x (x >= 0 finite, or +inf).
float FloatBelow(double x) {
  float f = float(x);
  if (double(f) > x) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}

}  // namespace

void FaceCoherence::Evaluate(const Vec3& eye, const std::vector<uint32_t>& tets,
                             uint64_t& exact_fallbacks) {
  const uint32_t n = uint32_t(tets.size());
  const double travelled = travelled_;
  const uint64_t exact = ParallelSum<uint64_t, uint32_t>(0, n, 2048, [&](uint32_t lo, uint32_t hi) {
    uint64_t fallbacks = 0;
    FaceSlackBatch b;
    uint32_t id[kBatch];
    for (uint32_t i0 = lo; i0 < hi; i0 += kBatch) {
      const uint32_t m = std::min<uint32_t>(kBatch, hi - i0);
      for (uint32_t l = 0; l < m; ++l) {
        id[l] = tets[i0 + l];
        const uint32_t* v = mesh_.tet(id[l]);
        for (int i = 0; i < 4; ++i) {
          const double* p = mesh_.position(v[i]);
          for (int k = 0; k < 3; ++k) b.q[i][k][l] = p[k] - eye[k];
        }
      }
      for (uint32_t l = m; l < kBatch; ++l)
        for (int i = 0; i < 4; ++i)
          for (int k = 0; k < 3; ++k) b.q[i][k][l] = 0;
      FilterFaceSlack(b);
      for (uint32_t l = 0; l < m; ++l) {
        const uint32_t t = id[l];
        // As ClassifyFaces: the filter's signs, Orient3d where it cannot tell.
        const uint32_t present = topo_.has_neighbor[t];
        const uint32_t bits = uint32_t(b.bits[l]);
        uint32_t mask = bits & (present | present << 4);
        for (uint32_t unsure = (bits >> 8) & present; unsure; unsure &= unsure - 1) {
          const int k = std::countr_zero(unsure);
          ++fallbacks;
          const uint32_t* v = mesh_.tet(t);
          const int side =
              Orient3d(mesh_.position(v[kTetFace[k][0]]), mesh_.position(v[kTetFace[k][1]]),
                       mesh_.position(v[kTetFace[k][2]]), eye.data());
          mask |= (uint32_t(side > 0) << (4 + k)) | (uint32_t(side < 0) << k);
        }
        masks_[t] = uint8_t(mask);
        // The eye may move min_k slack_k / normal_k before a sign can change (an undecided
        // face: slack <= 0, the tet is evaluated again at the next eye).
        float* normal = &normal_[4 * size_t(t)];
        if (normal[0] < 0) {  // first evaluation: the interior faces' normals, rounded up
          const uint32_t* v = mesh_.tet(t);
          for (int k = 0; k < 4; ++k) {
            const double len = PlaneNormalUpperBound(mesh_.position(v[kTetFace[k][0]]),
                                                     mesh_.position(v[kTetFace[k][1]]),
                                                     mesh_.position(v[kTetFace[k][2]]));
            float f = float(len);
            if (double(f) < len) f = std::nextafter(f, std::numeric_limits<float>::infinity());
            normal[k] = f;
          }
        }
        double radius = std::numeric_limits<double>::infinity();
        for (uint32_t f = present; f; f &= f - 1) {
          const int k = std::countr_zero(f);
          const double slack = b.slack[k][l];
          radius = std::min(radius, slack > 0 ? slack / double(normal[k]) * (1 - 1e-9) : 0.0);
        }
        float expiry = std::numeric_limits<float>::infinity();
        if (present) {
          double key = travelled + radius;
          key -= key * 4e-16;  // the sum's rounding
          expiry = FloatBelow(std::max(key, 0.0));
        }
        expiry_[t] = expiry;
      }
    }
    return fallbacks;
  });
  exact_fallbacks += exact;
}

uint64_t FaceCoherence::Classify(const Vec3& eye, const std::vector<uint8_t>* visible,
                                 std::vector<uint8_t>& masks, uint64_t& exact_fallbacks,
                                 uint64_t& rechecked) {
  const uint32_t nt = mesh_.num_tets();
  XMPVO_CHECK_EQ(topo_.has_neighbor.size(), size_t(nt));  // a Topology from BuildTopology
  if (!has_base()) {
    masks_.assign(nt, 0);
    expiry_.assign(nt, 0);  // every tet expired
    normal_.assign(4 * size_t(nt), -1.0f);  // computed at each tet's first evaluation
    travelled_ = 0;
    base_eye_ = eye;
  } else {
    // The path length, rounded up: it bounds the distance from any earlier eye.
    const double step = Length(Sub(eye, last_eye_)) * (1 + 1e-9) + 1e-300;
    travelled_ = (travelled_ + step) * (1 + 1e-15);
  }
  last_eye_ = eye;
  // One pass: the frame's masks of the tets the move cannot have changed, and the others
  // (expired), in increasing order. A tet outside the frustum gets no arcs this frame
  // whatever its mask: it stays expired, to be evaluated at the first eye that sees it.
  // The frustum: invisible tets and the faces towards them take no arcs (as ClassifyFaces
  // with `visible`).
  masks.resize(nt);
  auto frame_mask = [&](uint32_t t) {
    uint32_t mask = masks_[t];
    if (visible && (*visible)[t] != 2) {  // 2: every neighbour visible
      uint32_t present = 15;
      const uint32_t* nb = &topo_.tet_neighbor[4 * size_t(t)];
      for (int k = 0; k < 4; ++k)
        if (nb[k] != kNoCell && !(*visible)[nb[k]]) present &= ~(1u << k);
      mask &= present | present << 4;
    }
    masks[t] = uint8_t(mask);
    return uint64_t(kBits[mask & 15] + kBits[mask >> 4]);
  };
  constexpr uint32_t kBlock = 16384;
  const uint32_t blocks = (nt + kBlock - 1) / kBlock;
  std::vector<std::vector<uint32_t>> found(blocks);
  std::vector<uint64_t> block_arcs(blocks, 0);
  const double travelled = travelled_;
  ParallelFor<uint32_t>(0, blocks, 1, [&](uint32_t blk) {
    const uint32_t lo = blk * kBlock, hi = std::min(nt, lo + kBlock);
    uint64_t c = 0;
    for (uint32_t t = lo; t < hi; ++t) {
      if (visible && !(*visible)[t]) {
        masks[t] = 0;
      } else if (!(travelled < double(expiry_[t]))) {
        found[blk].push_back(t);
      } else {
        c += frame_mask(t);
      }
    }
    block_arcs[blk] = c;
  });
  stale_.clear();
  for (const std::vector<uint32_t>& f : found) stale_.insert(stale_.end(), f.begin(), f.end());
  Evaluate(eye, stale_, exact_fallbacks);
  rechecked = 4 * uint64_t(stale_.size());
  uint64_t arcs = 0;
  for (uint64_t c : block_arcs) arcs += c;
  arcs += ParallelSum<uint64_t, uint32_t>(0, uint32_t(stale_.size()), 4096,
                                          [&](uint32_t lo, uint32_t hi) {
                                            uint64_t c = 0;
                                            for (uint32_t i = lo; i < hi; ++i)
                                              c += frame_mask(stale_[i]);
                                            return c;
                                          });
  return arcs / 2;
}

}  // namespace xmpvo
