// SPDX-License-Identifier: Apache-2.0
#include "render/tet_ray.h"

#include "engine/geometry/predicates.h"

namespace xmpvo {

void ResolveEyePlanes(const RayFrame& rf, TetClip* c, uint32_t near_mask, const double* tol_den) {
  for (int k = 0; k < 4; ++k) {
    if (!(near_mask >> k & 1)) continue;
    const double* a = c->p[kTetFace[k][0]];
    const double* b = c->p[kTetFace[k][1]];
    const double* cc = c->p[kTetFace[k][2]];
    const int inner = Orient3d(a, b, cc, c->p[k]);
    if (inner == 0) continue;  // flat: the float clip leaves it (nearly) empty anyway
    c->inner[k] = int8_t(inner);
    // The eye is inside face k's half-space iff off >= 0.
    const int side = Orient3d(a, b, cc, rf.eye.data()) * inner;
    if (side == 0) {
      c->off[k] = 0;
      c->eye_plane |= 1u << k;
      c->den_tol[k] = tol_den[k];
    } else if ((c->off[k] > 0) != (side > 0)) {
      c->off[k] = -c->off[k];  // tiny, and now on the right side
    }
    if (c->off[k] == 0 && side != 0) c->off[k] = side * std::numeric_limits<double>::denorm_min();
  }
}

bool ClipRayOnEyePlanes(const TetClip& c, const RayFrame& rf, double sx, double sy, double* t_in,
                        double* t_out) {
  double lo = 0, hi = std::numeric_limits<double>::infinity();
  bool outside = false;
  const double dn = std::abs(sx) + std::abs(sy) + 1;
  for (int k = 0; k < 4; ++k) {
    double den = c.n[k][0] * sx + (c.n[k][1] * sy + c.n[k][2]);
    if ((c.eye_plane >> k & 1) && std::abs(den) <= c.den_tol[k] * dn) {
      // The eye is on this plane: the ray's side decides, exactly; in the plane, the tie rule.
      const Vec3 d = rf.WorldDirection(sx, sy);
      const double* a = c.p[kTetFace[k][0]];
      const double* b = c.p[kTetFace[k][1]];
      const double* cc = c.p[kTetFace[k][2]];
      int side = OrientDirection(a, b, cc, d.data()) * c.inner[k];
      if (side == 0) side = PlanePerturbedSide(a, b, cc) * c.inner[k];
      den = side > 0 ? -1.0 : 1.0;  // into the tet: no bound; out of it: empty (off is 0)
    }
    const double r = c.off[k] / den;
    lo = den < 0 && r > lo ? r : lo;
    hi = den > 0 && r < hi ? r : hi;
    outside |= den == 0 && c.off[k] < 0;
  }
  *t_in = lo;
  *t_out = hi;
  return hi > lo && !outside;
}

}  // namespace xmpvo
