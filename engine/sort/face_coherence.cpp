#include "engine/sort/face_coherence.h"

#include <atomic>
#include <cmath>

#include "engine/geometry/predicates.h"
#include "engine/sort/face_sides.h"
#include "engine/util/parallel.h"

namespace xmpvo {

namespace {

constexpr int kBuckets = 64;

// Bits set in a byte's nibbles: the arcs a mask holds.
int MaskArcs(uint8_t m) { return std::popcount(unsigned(m)); }

}  // namespace

void FaceCoherence::Rebase(const Vec3& eye, uint64_t& exact_fallbacks) {
  const uint32_t nt = mesh_.num_tets();
  base_eye_ = eye;
  ClassifyFaces(mesh_, topo_, eye, base_, exact_fallbacks, nullptr);
  const BoundingBox box = VertexBounds(mesh_);
  const double diagonal = Length(Sub(box.hi, box.lo));
  unit_ = (diagonal > 0 ? diagonal : 1.0) * std::ldexp(1.0, -40);
  // Bucket of each interior tet face, then a counting sort (buckets in increasing order,
  // faces in increasing order within one: deterministic).
  std::vector<uint8_t> bucket(4 * size_t(nt), kBuckets);
  ParallelFor<uint32_t>(0, nt, 1024, [&](uint32_t t) {
    const uint32_t* v = mesh_.tet(t);
    for (int k = 0; k < 4; ++k) {
      if (topo_.tet_neighbor[4 * size_t(t) + k] == kNoCell) continue;
      const double d = PlaneDistanceLowerBound(mesh_.position(v[kTetFace[k][0]]),
                                               mesh_.position(v[kTetFace[k][1]]),
                                               mesh_.position(v[kTetFace[k][2]]), eye.data());
      int e = 0;
      std::frexp(d / unit_, &e);  // d / unit in [2^(e-1), 2^e)
      bucket[4 * size_t(t) + k] = uint8_t(d > 0 ? std::clamp(e, 0, kBuckets - 1) : 0);
    }
  });
  bucket_start_.assign(kBuckets + 1, 0);
  for (uint8_t b : bucket)
    if (b < kBuckets) ++bucket_start_[b + 1];
  for (int b = 0; b < kBuckets; ++b) bucket_start_[b + 1] += bucket_start_[b];
  by_bucket_.resize(bucket_start_[kBuckets]);
  std::vector<uint32_t> next(bucket_start_.begin(), bucket_start_.end() - 1);
  for (uint32_t f = 0; f < bucket.size(); ++f)
    if (bucket[f] < kBuckets) by_bucket_[next[bucket[f]]++] = f;
}

uint64_t FaceCoherence::Classify(const Vec3& eye, const std::vector<uint8_t>* visible,
                                 std::vector<uint8_t>& masks, uint64_t& exact_fallbacks,
                                 uint64_t& rechecked) {
  const uint32_t nt = mesh_.num_tets();
  // The faces the move from the base eye may flip: every bucket whose lower distance bound
  // does not exceed the move (rounded up; the bucket edges are exact powers of two).
  uint32_t candidates = 0;
  if (has_base()) {
    const double moved = Length(Sub(eye, base_eye_)) * (1 + 1e-9) + 1e-300;
    int last = 0;  // buckets [0, last) are candidates
    while (last < kBuckets && (last == 0 || std::ldexp(unit_, last - 1) * (1 - 1e-9) <= moved))
      ++last;
    candidates = bucket_start_[last];
  }
  if (!has_base() || candidates > by_bucket_.size() / 4) {
    Rebase(eye, exact_fallbacks);
    rechecked = by_bucket_.size();
    candidates = 0;
  } else {
    rechecked = candidates;
  }
  masks = base_;
  // Two faces of one tet may be candidates on different threads: byte-wide atomics, each
  // touching its own face's two bits.
  ParallelFor<uint32_t>(0, candidates, 2048, [&](uint32_t i) {
    const uint32_t f = by_bucket_[i], t = f >> 2, k = f & 3;
    const uint32_t* v = mesh_.tet(t);
    const int side = Orient3d(mesh_.position(v[kTetFace[k][0]]), mesh_.position(v[kTetFace[k][1]]),
                              mesh_.position(v[kTetFace[k][2]]), eye.data());
    // As ClassifyFaces: the eye on the outer side puts the neighbour in front (bit 4 + k).
    const uint8_t set = uint8_t((side > 0 ? 1u << (4 + k) : 0u) | (side < 0 ? 1u << k : 0u));
    std::atomic_ref<uint8_t> m(masks[t]);
    m.fetch_and(uint8_t(~((1u << k) | (1u << (4 + k)))));
    m.fetch_or(set);
  });
  // The frustum: invisible tets and the faces towards them take no arcs.
  if (visible) {
    ParallelFor<uint32_t>(0, nt, 4096, [&](uint32_t t) {
      if ((*visible)[t]) return;
      std::atomic_ref<uint8_t>(masks[t]).store(0);
      for (int k = 0; k < 4; ++k) {
        const uint32_t n = topo_.tet_neighbor[4 * size_t(t) + k];
        if (n == kNoCell || !(*visible)[n]) continue;
        for (int j = 0; j < 4; ++j)
          if (topo_.tet_neighbor[4 * size_t(n) + j] == t)
            std::atomic_ref<uint8_t>(masks[n]).fetch_and(uint8_t(~((1u << j) | (1u << (4 + j)))));
      }
    });
  }
  const uint64_t arcs = ParallelSum<uint64_t, uint32_t>(0, nt, 8192, [&](uint32_t lo, uint32_t hi) {
    uint64_t c = 0;
    for (uint32_t t = lo; t < hi; ++t) c += uint64_t(MaskArcs(masks[t]));
    return c;
  });
  return arcs / 2;
}

}  // namespace xmpvo
