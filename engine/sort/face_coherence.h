// MPVO's face classification along a camera path, reusing what an earlier eye knew. A face's
// arc flips only when the eye crosses its plane, so faces whose plane lies farther from the
// base eye (the last eye classified from scratch) than the eye has moved since keep their
// sides: only the others are evaluated again, with the exact Orient3d. Distances are lower
// bounds safe against rounding (PlaneDistanceLowerBound), so the masks are always exactly
// those of ClassifyFaces for the same eye and frustum, whatever eye came before.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/geometry/camera.h"
#include "engine/mesh/tet_mesh.h"
#include "engine/mesh/topology.h"

namespace xmpvo {

class FaceCoherence {
 public:
  // The mesh and topology must outlive it. Holds ~17 bytes per tet after the first eye.
  FaceCoherence(const TetMesh& mesh, const Topology& topo) : mesh_(mesh), topo_(topo) {}

  // ClassifyFaces(mesh, topo, eye, masks, exact_fallbacks, visible), same masks and return
  // value. Starts again from scratch (a new base eye) when the move from the base eye makes
  // more than a quarter of the faces candidates, or on the first call. `rechecked` gets the
  // tet faces evaluated (all interior ones from scratch).
  uint64_t Classify(const Vec3& eye, const std::vector<uint8_t>* visible,
                    std::vector<uint8_t>& masks, uint64_t& exact_fallbacks, uint64_t& rechecked);

  bool has_base() const { return !base_.empty(); }
  const Vec3& base_eye() const { return base_eye_; }

 private:
  void Rebase(const Vec3& eye, uint64_t& exact_fallbacks);

  const TetMesh& mesh_;
  const Topology& topo_;
  Vec3 base_eye_{0, 0, 0};
  std::vector<uint8_t> base_;  // ClassifyFaces' masks at base_eye_, no frustum
  // Interior tet faces (4t+k) by increasing bucket of their planes' distance from the base
  // eye; bucket b > 0 holds distances of at least unit_ * 2^(b-1).
  std::vector<uint32_t> by_bucket_;
  std::vector<uint32_t> bucket_start_;  // kBuckets + 1
  double unit_ = 0;
};

}  // namespace xmpvo
