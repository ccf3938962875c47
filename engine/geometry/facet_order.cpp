#include "engine/geometry/facet_order.h"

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

// +1 when all of `x` is weakly on the eye's side of the plane of `t` (some strictly),
// -1 when all weakly on the far side, 0 otherwise (straddling, or all in the plane).
int SideOfPlane(const double* e, Tri t, Tri x) {
  const int eye = Orient3d(t[0], t[1], t[2], e);
  bool near = false, far = false;
  for (int i = 0; i < 3; ++i) {
    const int s = Side(t[0], t[1], t[2], x[i]) * eye;
    near |= s > 0;
    far |= s < 0;
  }
  return near == far ? 0 : (near ? 1 : -1);
}

// Point p strictly inside the cone from the eye over triangle t.
bool InsideCone(const double* e, Tri t, const double* p) {
  const int s = Orient3d(e, t[0], t[1], t[2]);
  return Side(e, t[0], t[1], p) == s && Side(e, t[1], t[2], p) == s && Side(e, t[2], t[0], p) == s;
}

// Depth at a witness ray through vertex x of one triangle, inside the cone of the other
// triangle t: +1 when x is nearer than t there, -1 farther, 0 touching.
inline int DepthAtVertex(const double* e, Tri t, const double* x) {
  return Side(t[0], t[1], t[2], x) * Orient3d(t[0], t[1], t[2], e);
}

// A ray from the eye meeting the interiors of both cones, and the depth order along it:
// a vertex of one strictly inside the other's cone, or a proper crossing of two edges as
// seen from the eye. kUndecided when no such witness decides.
FacetOrder Witness(const double* e, Tri a, Tri b) {
  for (int i = 0; i < 3; ++i) {
    if (InsideCone(e, b, a[i]))
      if (int s = DepthAtVertex(e, b, a[i]); s != 0) return s > 0 ? FacetOrder::kFirstNearer : FacetOrder::kSecondNearer;
    if (InsideCone(e, a, b[i]))
      if (int s = DepthAtVertex(e, a, b[i]); s != 0) return s > 0 ? FacetOrder::kSecondNearer : FacetOrder::kFirstNearer;
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double *p = a[i], *q = a[(i + 1) % 3], *r = b[j], *s = b[(j + 1) % 3];
      if (p == r || p == s || q == r || q == s) continue;  // edges sharing a vertex do not cross
      // Edges pq and rs cross as seen from the eye (all four orientations agree).
      const int o1 = Orient3d(e, p, q, r);
      if (o1 == 0 || Orient3d(e, p, q, s) != -o1 || Orient3d(e, r, s, q) != o1 || Orient3d(e, r, s, p) != -o1)
        continue;
      // rs nearer than pq at the crossing iff s lies on the eye's side of plane (p,q,r).
      const int depth = Orient3d(p, q, r, s) * Orient3d(p, q, r, e);
      if (depth != 0) return depth > 0 ? FacetOrder::kSecondNearer : FacetOrder::kFirstNearer;
    }
  return FacetOrder::kUndecided;
}

}  // namespace

int VertexDepthInCone(const double* e, const double* const t[3], const double* x) {
  return InsideCone(e, t, x) ? DepthAtVertex(e, t, x) : 0;
}

FacetOrder CompareFacets(const double* e, const double* const a[3], const double* const b[3]) {
  // A witness settles overlap and depth at once (the common case for facets that overlap);
  // without one, the cones are disjoint or overlap only degenerately (coinciding edges).
  if (FacetOrder w = Witness(e, a, b); w != FacetOrder::kUndecided) return w;
  if (!ConesOverlap(e, a, b)) return FacetOrder::kDisjoint;
  if (int s = SideOfPlane(e, b, a); s != 0) return s > 0 ? FacetOrder::kFirstNearer : FacetOrder::kSecondNearer;
  if (int s = SideOfPlane(e, a, b); s != 0) return s > 0 ? FacetOrder::kSecondNearer : FacetOrder::kFirstNearer;
  return FacetOrder::kUndecided;
}

}  // namespace xmpvo
