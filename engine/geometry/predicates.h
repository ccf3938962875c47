// All geometric predicates of xmpvo, in one place (Geogram style). Each returns an exact
// sign: a floating-point filter answers when its error bound allows, otherwise an exact
// evaluation (expansion arithmetic) decides. Nothing else in xmpvo computes a raw
// determinant to decide a sign. Points are pointers to 3 (or 2) doubles.
#pragma once

#include <atomic>
#include <cstdint>

namespace xmpvo {

// Sign of det[b-a, c-a, d-a]: +1 when d lies on the side of the plane through a, b, c
// that (b-a) x (c-a) points to, -1 on the other side, 0 when the four are coplanar.
// A tetrahedron (p0,p1,p2,p3) is positively oriented when Orient3d(p0,p1,p2,p3) > 0.
int Orient3d(const double* a, const double* b, const double* c, const double* d);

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

// How often the predicates ran and how often the filter could not decide.
struct PredicateStats {
  uint64_t orient3d_calls = 0, orient3d_exact = 0;
  uint64_t orient2d_calls = 0, orient2d_exact = 0;
};
PredicateStats GetPredicateStats();
void ResetPredicateStats();

}  // namespace xmpvo
