// SPDX-License-Identifier: Apache-2.0
// MPVO's face classification along a camera path, reusing what earlier eyes knew. A face's
// arc flips only when the eye crosses its plane, and the determinant that decides it is
// affine in the eye with the face's normal as gradient: when a tet was classified at eye E
// with every interior face's determinant at least s_k away from zero (FilterFaceSlack, a
// bound safe against rounding) and normals at most N long (PlaneNormalUpperBound), its mask
// holds for every eye closer to E than min_k s_k / N. Each tet keeps that radius as an
// expiry on the path's accumulated length (rounded up), so a later eye re-evaluates only
// the tets whose expiry it has reached; no distances are computed apart from the
// classification itself. The masks are always exactly ClassifyFaces' for the same eye and
// frustum, whatever eyes came before.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/geometry/camera.h"
#include "engine/mesh/tet_mesh.h"
#include "engine/mesh/topology.h"

namespace xmpvo {

class FaceCoherence {
 public:
  // The mesh and topology must outlive it. Holds ~21 bytes per tet after the first eye.
  FaceCoherence(const TetMesh& mesh, const Topology& topo) : mesh_(mesh), topo_(topo) {}

  // ClassifyFaces(mesh, topo, eye, masks, exact_fallbacks, visible), same masks and return
  // value (exact_fallbacks counts the filter's misses among the faces evaluated). Evaluates
  // the expired tets inside the frustum (`visible`; all of them on the first call, every
  // one after a jump); the others keep their masks. `rechecked` gets the tet faces
  // evaluated (4 per tet).
  uint64_t Classify(const Vec3& eye, const std::vector<uint8_t>* visible,
                    std::vector<uint8_t>& masks, uint64_t& exact_fallbacks, uint64_t& rechecked);

  bool has_base() const { return !masks_.empty(); }
  // The first eye (face_rebased: a state's first sort).
  const Vec3& base_eye() const { return base_eye_; }

 private:
  // Classifies the tets `tets` at `eye` into masks_ and expiry_.
  void Evaluate(const Vec3& eye, const std::vector<uint32_t>& tets, uint64_t& exact_fallbacks);

  const TetMesh& mesh_;
  const Topology& topo_;
  Vec3 base_eye_{0, 0, 0};
  Vec3 last_eye_{0, 0, 0};
  double travelled_ = 0;         // path length since the first eye, rounded up
  std::vector<uint8_t> masks_;   // ClassifyFaces' masks at the last eye, no frustum
  std::vector<float> expiry_;    // per tet: its mask holds while travelled_ < expiry_
  std::vector<float> normal_;    // per tet face: upper bound of its normal's length (< 0: not yet)
  std::vector<uint32_t> stale_;  // this eye's expired tets (kept for its capacity)
};

}  // namespace xmpvo
