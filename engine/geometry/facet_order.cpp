// SPDX-License-Identifier: Apache-2.0
#include "engine/geometry/facet_order.h"

#include <optional>

#include "engine/geometry/predicates.h"

namespace xmpvo {

namespace {

using Tri = const double* const*;

// Orient3d with the shortcut that a point equal to one of the plane's points is on it
// (adjacent facets share vertices; the filter cannot decide those and would go exact).
inline int Side(const double* p, const double* q, const double* r, const double* x) {
  if (x == p || x == q || x == r) return 0;
  return Orient3d(p, q, r, x);
}

// True when the plane through the eye, p and q has all of `x` weakly on one side and all
// of `y` weakly on the other, each set off the plane somewhere.
bool Separates(const double* e, const double* p, const double* q, Tri x, Tri y) {
  int sx[3], sy[3];
  bool x_pos = false, x_neg = false, y_pos = false, y_neg = false;
  for (int i = 0; i < 3; ++i) {
    sx[i] = Side(e, p, q, x[i]);
    x_pos |= sx[i] > 0;
    x_neg |= sx[i] < 0;
  }
  if (x_pos && x_neg) return false;
  for (int i = 0; i < 3; ++i) {
    sy[i] = Side(e, p, q, y[i]);
    y_pos |= sy[i] > 0;
    y_neg |= sy[i] < 0;
  }
  if (y_pos && y_neg) return false;
  return (x_pos && y_neg) || (x_neg && y_pos);
}

bool ConesOverlap(const double* e, Tri a, Tri b) {
  for (int i = 0; i < 3; ++i) {
    if (Separates(e, a[i], a[(i + 1) % 3], a, b)) return false;
    if (Separates(e, b[i], b[(i + 1) % 3], a, b)) return false;
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (a[i] != b[j] && Separates(e, a[i], b[j], a, b)) return false;
  return true;
}

enum class PlaneSide { kNear, kFar, kStraddle, kInPlane };

// Where triangle x lies relative to the plane of t, seen from the eye: weakly on the eye's
// side (some vertex strictly), weakly on the far side, across it, or in it.
// `facing_t` is Orient3d(t[0], t[1], t[2], eye), the side of t's plane the eye is on.
PlaneSide SideOfPlane(Tri t, int facing_t, Tri x) {
  const int eye = facing_t;
  bool near = false, far = false;
  for (int i = 0; i < 3; ++i) {
    const int s = Side(t[0], t[1], t[2], x[i]) * eye;
    near |= s > 0;
    far |= s < 0;
  }
  if (near && far) return PlaneSide::kStraddle;
  if (near) return PlaneSide::kNear;
  return far ? PlaneSide::kFar : PlaneSide::kInPlane;
}

// Point p strictly inside the cone from the eye over triangle t.
bool InsideCone(const double* e, Tri t, int facing_t, const double* p) {
  const int s = -facing_t;  // Orient3d(e, t0, t1, t2): an odd permutation of (t0, t1, t2, e)
  return Side(e, t[0], t[1], p) == s && Side(e, t[1], t[2], p) == s && Side(e, t[2], t[0], p) == s;
}

// Depth at a witness ray through vertex x of one triangle, inside the cone of the other
// triangle t: +1 when x is nearer than t there, -1 farther, 0 touching.
inline int DepthAtVertex(Tri t, int facing_t, const double* x) {
  return Side(t[0], t[1], t[2], x) * facing_t;
}

// Edges pq (of a) and rs (of b), sharing no vertex, cross properly as seen from the eye:
// then 0 is returned when they touch in depth, else +1 when a is nearer at the crossing,
// -1 when b is. Returns 2 when they do not cross.
inline int EdgeCrossingDepth(const double* e, const double* p, const double* q, const double* r,
                             const double* s) {
  const int o1 = Orient3d(e, p, q, r);
  if (o1 == 0 || Orient3d(e, p, q, s) != -o1 || Orient3d(e, r, s, q) != o1 ||
      Orient3d(e, r, s, p) != -o1)
    return 2;
  // rs nearer than pq at the crossing iff s lies on the eye's side of plane (p,q,r).
  return -Orient3d(p, q, r, s) * Orient3d(p, q, r, e);
}

constexpr int kSawFirst = 1, kSawSecond = 2;

inline int Answer(int depth_of_first) { return depth_of_first > 0 ? kSawFirst : kSawSecond; }

// Rays from the eye meeting the interiors of both cones, and the depth order along them: a
// vertex of one strictly inside the other's cone, or a proper crossing of two edges as seen
// from the eye. Returns the answers seen (kSawFirst: a nearer, kSawSecond: b nearer), after
// the first witness unless `all`.
int Witnesses(const double* e, Tri a, int fa, Tri b, int fb, bool all) {
  int seen = 0;
  for (int i = 0; i < 3; ++i) {
    if (InsideCone(e, b, fb, a[i]))
      if (int s = DepthAtVertex(b, fb, a[i]); s != 0) {
        seen |= Answer(s);
        if (!all) return seen;
      }
    if (InsideCone(e, a, fa, b[i]))
      if (int s = DepthAtVertex(a, fa, b[i]); s != 0) {
        seen |= Answer(-s);
        if (!all) return seen;
      }
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double *p = a[i], *q = a[(i + 1) % 3], *r = b[j], *s = b[(j + 1) % 3];
      if (p == r || p == s || q == r || q == s) continue;  // edges sharing a vertex do not cross
      const int depth = EdgeCrossingDepth(e, p, q, r, s);
      if (depth != 2 && depth != 0) {
        seen |= Answer(depth);
        if (!all) return seen;
      }
    }
  return seen;
}

FacetOrder FromSeen(int seen) {
  if (seen == kSawFirst) return FacetOrder::kFirstNearer;
  if (seen == kSawSecond) return FacetOrder::kSecondNearer;
  return FacetOrder::kUndecided;
}

}  // namespace

FacetOrder CompareFacets(const double* e, const double* const a[3], const double* const b[3],
                         int hint, int facing_a, int facing_b) {
  const int fa = facing_a ? facing_a : Orient3d(a[0], a[1], a[2], e);
  const int fb = facing_b ? facing_b : Orient3d(b[0], b[1], b[2], e);
  // A triangle wholly on one side of the other's plane settles the depth order for every
  // ray through both; then one strict witness of overlap (here the vertex proposed by the
  // floating-point search) is all that is left to show.
  auto from_a = [](PlaneSide s) {
    return s == PlaneSide::kNear ? FacetOrder::kFirstNearer : FacetOrder::kSecondNearer;
  };
  auto from_b = [](PlaneSide s) {
    return s == PlaneSide::kNear ? FacetOrder::kSecondNearer : FacetOrder::kFirstNearer;
  };
  auto decisive = [](PlaneSide s) { return s == PlaneSide::kNear || s == PlaneSide::kFar; };
  // A confirmed hint shows the interiors overlap; a triangle wholly on one side of the
  // other's plane then gives the order.
  const PlaneSide side_a = SideOfPlane(b, fb, a);
  std::optional<PlaneSide> side_b;
  bool witnessed = false;
  if (hint >= 0 && hint < 3) {
    witnessed = InsideCone(e, b, fb, a[hint]);
  } else if (hint >= 3 && hint < 6) {
    witnessed = InsideCone(e, a, fa, b[hint - 3]);
  } else if (hint >= 6 && hint < 15) {
    const int i = (hint - 6) / 3, j = (hint - 6) % 3;
    const double *p = a[i], *q = a[(i + 1) % 3], *r = b[j], *s = b[(j + 1) % 3];
    witnessed = p != r && p != s && q != r && q != s && EdgeCrossingDepth(e, p, q, r, s) != 2;
  }
  if (witnessed) {
    if (decisive(side_a)) return from_a(side_a);
    side_b = SideOfPlane(a, fa, b);
    if (decisive(*side_b)) return from_b(*side_b);
  }
  // Overlap and a first depth answer from a witness ray.
  const int seen = Witnesses(e, a, fa, b, fb, false);
  if (!seen) {
    // No strict witness: disjoint, or overlapping only degenerately.
    if (!ConesOverlap(e, a, b)) return FacetOrder::kDisjoint;
    if (side_a == PlaneSide::kInPlane) {
      // Coincident facets (a crack of zero width): the ray leaves the cell of the
      // back-facing one and enters the cell of the front-facing one at the same point.
      if (fa < 0 && fb > 0) return FacetOrder::kFirstNearer;
      if (fa > 0 && fb < 0) return FacetOrder::kSecondNearer;
      return FacetOrder::kUndecided;  // overlapping with the same orientation: corrupt
    }
  }
  // The answer must agree with a plane that has one triangle on one side; when each
  // straddles the other's plane they may intersect: then witnesses on the two sides of
  // the intersection disagree, and the pair is undecided.
  FacetOrder plane = FacetOrder::kUndecided;
  if (decisive(side_a)) {
    plane = from_a(side_a);
  } else if (side_a == PlaneSide::kStraddle) {
    if (!side_b) side_b = SideOfPlane(a, fa, b);
    if (decisive(*side_b))
      plane = from_b(*side_b);
    else if (*side_b == PlaneSide::kStraddle)
      return FromSeen(seen | Witnesses(e, a, fa, b, fb, true));
  }
  if (!seen) return plane;
  return FromSeen(seen) == plane ? plane : FacetOrder::kUndecided;
}

}  // namespace xmpvo
