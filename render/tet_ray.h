// SPDX-License-Identifier: Apache-2.0
// TetRay: the exact segment of a pixel ray through one tetrahedron, and the scalar at its
// ends, for the splat compositor. (The reference ray caster computes its segments on its
// own, in world coordinates from barycentric coordinates, so that a bug here shows.)
//
// Everything is in camera space, eye at the origin: a point p has coordinates
// ((p - eye) . right, (p - eye) . up, (p - eye) . forward). The ray of pixel (x, y) is
// t * (sx, sy, 1), t >= 0, with sx, sy computed exactly as CameraFrame::Direction does, so
// it is the audit's ray (frame.Direction(x + 0.5, y + 0.5, w, h)); t is the depth along
// forward, and a segment's length is (t_out - t_in) * |(sx, sy, 1)|. All in double.
//
// Ownership (watertight): every point of a ray lies in exactly one cell. The float clip
// is right but for rays lying in a face's plane, where two cells would both take (or both
// drop) the stretch. Such a ray starts at the eye, so the eye lies on that plane: when the
// float test cannot rule that out, MakeTetClip decides it with Orient3d on the world
// coordinates, and for those faces ClipRay decides the ray's side with OrientDirection
// when its float test cannot; a ray exactly in the plane belongs to the cell on the side
// the fixed symbolic displacement (eps, eps^2, eps^3) points to (PlanePerturbedSide), the
// same for every face, so exactly one of the two cells (and one cell around an edge).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "engine/geometry/camera.h"
#include "engine/mesh/tet_mesh.h"
#include "engine/mesh/topology.h"

namespace xmpvo {

// The camera in the form the clip needs. `frame` must come from MakeCameraFrame.
struct RayFrame {
  Vec3 eye;
  CameraFrame frame;
  uint32_t width = 0, height = 0;

  RayFrame(const Camera& c, const CameraFrame& f)
      : eye(c.eye), frame(f), width(c.width), height(c.height) {}
  // Image-plane coordinates of pixel centres: the terms of CameraFrame::Direction.
  double Sx(uint32_t x) const { return (2.0 * (double(x) + 0.5) / width - 1.0) * frame.tan_half_x; }
  double Sy(uint32_t y) const {
    return (1.0 - 2.0 * (double(y) + 0.5) / height) * frame.tan_half_y;
  }
  static double LengthFactor(double sx, double sy) { return std::sqrt(sx * sx + sy * sy + 1.0); }
  // The world direction of the ray (sx, sy): the same operations as CameraFrame::Direction.
  Vec3 WorldDirection(double sx, double sy) const {
    return Add(frame.forward, Add(Scale(frame.right, sx), Scale(frame.up, sy)));
  }
  void ToCamera(const double* p, double q[3]) const {
    const Vec3 d = {p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]};
    q[0] = Dot(d, frame.right);
    q[1] = Dot(d, frame.up);
    q[2] = Dot(d, frame.forward);
  }
};

// One tet, ready to clip rays: its camera-space vertices, outward face planes (face k
// opposite vertex k: inside iff n[k] . q <= off[k]) and the linear scalar s(q) = s0 + g . q.
struct TetClip {
  double q[4][3];
  double n[4][3];
  double off[4];
  double s0, g[3];
  float s_lo, s_hi;  // the vertex scalars' range: the ends are clamped into it
  // Faces whose plane holds the eye exactly (bit k; their off[k] is 0): rays near such a
  // plane are decided exactly (ClipRayOnEyePlanes). Mostly 0.
  uint32_t eye_plane = 0;
  const double* p[4];  // world positions
  int8_t inner[4];     // Orient3d(face k, vertex k): the tet's side of face k's plane
  double den_tol[4];   // |den| below den_tol * |(sx, sy, 1)|_1 may have the wrong sign
};

// Builds the exact parts of the TetClip of a tet with a face plane through (or very near)
// the eye; out of line, rare.
void ResolveEyePlanes(const RayFrame& rf, TetClip* c, uint32_t near_mask, const double* tol_den);
// ClipRay for a tet with eye_plane != 0.
bool ClipRayOnEyePlanes(const TetClip& c, const RayFrame& rf, double sx, double sy, double* t_in,
                        double* t_out);

// Builds the TetClip of tet `t`; `scalar` has one value per vertex, or with `per_tet` one
// per tet (then constant in the tet).
inline void MakeTetClip(const TetMesh& mesh, const float* scalar, bool per_tet, const RayFrame& rf,
                        uint32_t t, TetClip* c) {
  const uint32_t* v = mesh.tet(t);
  float s[4];
  for (int k = 0; k < 4; ++k) {
    rf.ToCamera(mesh.position(v[k]), c->q[k]);
    s[k] = scalar[per_tet ? t : v[k]];
  }
  c->s_lo = std::min({s[0], s[1], s[2], s[3]});
  c->s_hi = std::max({s[0], s[1], s[2], s[3]});
  double grad_weight[4] = {0, 0, 0, 0};
  bool degenerate = false;
  // Float error bounds of off and den (the camera-space q carry rounding of ~4 ulp of their
  // magnitude R; n of edges E): generous, they only send the rare candidates to the exact
  // test.
  double r1 = 0;
  for (int k = 0; k < 4; ++k) {
    c->p[k] = mesh.position(v[k]);
    r1 = std::max(r1, std::abs(c->q[k][0]) + std::abs(c->q[k][1]) + std::abs(c->q[k][2]));
  }
  uint32_t near_mask = 0;
  double tol_den[4];
  c->eye_plane = 0;
  for (int k = 0; k < 4; ++k) {
    const double* a = c->q[kTetFace[k][0]];
    const double* b = c->q[kTetFace[k][1]];
    const double* cc = c->q[kTetFace[k][2]];
    const Vec3 ab = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const Vec3 ac = {cc[0] - a[0], cc[1] - a[1], cc[2] - a[2]};
    // (right, up, forward) is left-handed (up = right x forward), so the outward normal of
    // a positively oriented tet is (c - a) x (b - a) here.
    const Vec3 n = Cross(ac, ab);
    for (int j = 0; j < 3; ++j) c->n[k][j] = n[j];
    c->off[k] = n[0] * a[0] + n[1] * a[1] + n[2] * a[2];
    const double e1 = std::abs(ab[0]) + std::abs(ab[1]) + std::abs(ab[2]) + std::abs(ac[0]) +
                      std::abs(ac[1]) + std::abs(ac[2]);
    tol_den[k] = 1e-12 * e1 * (r1 + e1);
    if (std::abs(c->off[k]) <= tol_den[k] * r1) near_mask |= 1u << k;
    // Barycentric k: lambda_k(q) = (n . q - off) / (n . q_k - off), so its gradient is
    // n / d_k, d_k < 0 for outward normals. A sliver rounded flat gets a constant scalar.
    const double d = n[0] * c->q[k][0] + n[1] * c->q[k][1] + n[2] * c->q[k][2] - c->off[k];
    if (!(d < 0)) degenerate = true;
    grad_weight[k] = k == 0 ? 0.0 : (double(s[k]) - s[0]) / d;
  }
  if (near_mask) ResolveEyePlanes(rf, c, near_mask, tol_den);
  if (degenerate) {
    c->g[0] = c->g[1] = c->g[2] = 0;
    c->s0 = (double(s[0]) + s[1] + s[2] + s[3]) / 4;
    return;
  }
  for (int j = 0; j < 3; ++j)
    c->g[j] =
        grad_weight[1] * c->n[1][j] + grad_weight[2] * c->n[2][j] + grad_weight[3] * c->n[3][j];
  c->s0 = s[0] - (c->g[0] * c->q[0][0] + c->g[1] * c->q[0][1] + c->g[2] * c->q[0][2]);
}

// The segment [t_in, t_out] of the ray t * (sx, sy, 1), t >= 0, inside the closed tet; true
// when it is non-empty (t_out > t_in).
inline bool ClipRay(const TetClip& c, const RayFrame& rf, double sx, double sy, double* t_in,
                    double* t_out) {
  if (c.eye_plane) [[unlikely]]
    return ClipRayOnEyePlanes(c, rf, sx, sy, t_in, t_out);
  // Branch-free over the faces (the splat calls this ~100M times per frame): entering faces
  // (den < 0) raise t_in, leaving ones (den > 0) lower t_out; a face parallel to the ray
  // (den == 0) empties the segment when the ray runs outside it. The row term
  // n[k][1] * sy + n[k][2] is grouped so that a caller looping over x can hoist it.
  double den[4], r[4];
  for (int k = 0; k < 4; ++k) {
    den[k] = c.n[k][0] * sx + (c.n[k][1] * sy + c.n[k][2]);
    r[k] = c.off[k] / den[k];
  }
  double lo = 0, hi = std::numeric_limits<double>::infinity();
  bool outside = false;
  for (int k = 0; k < 4; ++k) {
    lo = den[k] < 0 && r[k] > lo ? r[k] : lo;
    hi = den[k] > 0 && r[k] < hi ? r[k] : hi;
    outside |= den[k] == 0 && c.off[k] < 0;
  }
  *t_in = lo;
  *t_out = hi;
  return hi > lo && !outside;
}

// The scalar at ray parameter t of the pixel ray (sx, sy), clamped to the vertices' range.
inline float ScalarAt(const TetClip& c, double sx, double sy, double t) {
  const double s = c.s0 + t * (c.g[0] * sx + (c.g[1] * sy + c.g[2]));
  return std::clamp(static_cast<float>(s), c.s_lo, c.s_hi);
}

}  // namespace xmpvo
