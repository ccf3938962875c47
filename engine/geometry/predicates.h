// SPDX-License-Identifier: Apache-2.0
// All geometric predicates of xmpvo, in one place (Geogram style). Each returns an exact
// sign: a floating-point filter answers when its error bound allows, otherwise an exact
// evaluation (expansion arithmetic) decides. Nothing else in xmpvo computes a raw
// determinant to decide a sign. Points are pointers to 3 (or 2) doubles.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

namespace xmpvo {

// The domain where every predicate here is exact: each coordinate (of mesh vertices and
// of eyes alike) is 0 or has a magnitude in [2^-250, 2^250] (about 5.5e-76 to 1.8e75).
// Why: a coordinate of magnitude >= 2^-250 is a multiple of 2^-302, so every partial
// product of up to three coordinate differences (and their expansion components) is a
// multiple of 2^-906, a normal double: the exact stages never underflow. With magnitudes
// <= 2^250 no such product exceeds 2^753: they never overflow either. Outside the domain a
// sign may be wrong or a caller's CHECK fail, so input is checked where it enters
// (FinishMesh for meshes, the view and job readers for eyes) and refused with exit 2.
inline constexpr double kMinExactCoordinate = 0x1p-250;
inline constexpr double kMaxExactCoordinate = 0x1p250;
// True when x lies in that domain (0 or kMin <= |x| <= kMax; never NaN or infinity).
bool InExactRange(double x);
// "|x| is above 2^250 (1.8e75): ..." style reason for a coordinate outside the domain,
// naming the fix; empty when x is inside.
const char* ExactRangeProblem(double x);
// x as the shortest decimal that reads back as x, for those messages.
std::string FormatCoordinate(double x);

// Sign of det[b-a, c-a, d-a]: +1 when d lies on the side of the plane through a, b, c
// that (b-a) x (c-a) points to, -1 on the other side, 0 when the four are coplanar.
// A tetrahedron (p0,p1,p2,p3) is positively oriented when Orient3d(p0,p1,p2,p3) > 0.
int Orient3d(const double* a, const double* b, const double* c, const double* d);

// A lower bound on the distance from d to the plane through a, b, c, safe against every
// rounding (0 when the points are nearly coplanar or a, b, c nearly collinear): while d
// moves less than this, Orient3d(a, b, c, d) keeps its sign. What the coherent face
// classification (engine/sort/face_coherence.h) uses to skip faces an eye's move cannot flip.
double PlaneDistanceLowerBound(const double* a, const double* b, const double* c, const double* d);

// Sign of det[b-a, c-a, d] for a direction d (not a point): +1 when d points to the side of
// the plane through a, b, c that (b-a) x (c-a) points to. The side a ray e + t d, t > 0,
// runs to from an eye e on that plane. Counted as an orient3d call.
int OrientDirection(const double* a, const double* b, const double* c, const double* d);

// The side of the plane through a, b, c to which the symbolic displacement
// (eps, eps^2, eps^3), eps -> 0+, points: the sign of n . (eps, eps^2, eps^3) for
// n = (b-a) x (c-a), i.e. the sign of n's first nonzero component (x, then y, then z); 0
// only for collinear a, b, c. One fixed displacement for every plane, so a ray lying in a
// face shared by two cells is inside exactly one of them (the tie rule of the renderers).
int PlanePerturbedSide(const double* a, const double* b, const double* c);

// Sign of det[b-a, c-a] for 2D points: +1 when a, b, c turn counterclockwise.
int Orient2d(const double* a, const double* b, const double* c);

// The orientation filter, vectorised across the kFaceSideLanes lanes of a batch: for each
// lane, a tet's four vertices relative to the eye, q[i] = vertex i - eye (rounded), and
// per face k the determinants det0 = q1.(q2 x q3), det1 = -q0.(q2 x q3),
// det2 = q0.(q1 x q3), det3 = -q0.(q1 x q2) (positive for a positively oriented tet when
// the eye is on the inner side of face k). Shewchuk's static bound (the same as Orient3d's
// first stage, with its underflow guard) decides each sign: bits[l] gets bit k when det_k
// is certainly positive, bit 4 + k when certainly negative, bit 8 + k when the filter
// cannot tell (then call Orient3d on the face and the eye). Exact by construction: every
// lane rounds the operations of Orient3d's filter, without FMA, in the same order.
inline constexpr int kFaceSideLanes = 16;
struct FaceSideBatch {
  alignas(64) double q[4][3][kFaceSideLanes];
  alignas(64) int64_t bits[kFaceSideLanes];
};
void FilterFaceSides(FaceSideBatch& batch);
// The same bits, and per face k a lower bound on |exact det_k| (its float value less twice
// the filter's error bound; <= 0 when undecided). det_k is affine in the eye with gradient
// the face's normal (b-a) x (c-a), so while the eye moves less than slack / |normal| the
// sign of det_k cannot change: what coherent face classification skips faces with.
struct FaceSlackBatch : FaceSideBatch {
  alignas(64) double slack[4][kFaceSideLanes];
};
void FilterFaceSlack(FaceSlackBatch& batch);
// An upper bound on |(b-a) x (c-a)| (the exact normal's length), safe against rounding.
double PlaneNormalUpperBound(const double* a, const double* b, const double* c);

// How often the predicates ran and how often the filter could not decide.
struct PredicateStats {
  uint64_t orient3d_calls = 0, orient3d_exact = 0;
  uint64_t orient2d_calls = 0, orient2d_exact = 0;
};
PredicateStats GetPredicateStats();
void ResetPredicateStats();

}  // namespace xmpvo
