#include "engine/geometry/facet_order.h"

#include "engine/geometry/predicates.h"

namespace xmpvo {

namespace {

using Tri = const double* const*;

// True when the plane through the eye, p and q has all of `x` weakly on one side and all
// of `y` weakly on the other, each set off the plane somewhere.
bool Separates(const double* e, const double* p, const double* q, Tri x, Tri y) {
  int sx[3], sy[3];
  bool x_pos = false, x_neg = false, y_pos = false, y_neg = false;
  for (int i = 0; i < 3; ++i) {
    sx[i] = Orient3d(e, p, q, x[i]);
    x_pos |= sx[i] > 0;
    x_neg |= sx[i] < 0;
  }
  if (x_pos && x_neg) return false;
  for (int i = 0; i < 3; ++i) {
    sy[i] = Orient3d(e, p, q, y[i]);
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
    const int s = Orient3d(t[0], t[1], t[2], x[i]) * eye;
    near |= s > 0;
    far |= s < 0;
  }
  return near == far ? 0 : (near ? 1 : -1);
}

// Point p strictly inside the cone from the eye over triangle t.
bool InsideCone(const double* e, Tri t, const double* p) {
  const int s = Orient3d(e, t[0], t[1], t[2]);
  return Orient3d(e, t[0], t[1], p) == s && Orient3d(e, t[1], t[2], p) == s && Orient3d(e, t[2], t[0], p) == s;
}

}  // namespace

FacetOrder CompareFacets(const double* e, const double* const a[3], const double* const b[3]) {
  if (!ConesOverlap(e, a, b)) return FacetOrder::kDisjoint;
  if (int s = SideOfPlane(e, b, a); s != 0) return s > 0 ? FacetOrder::kFirstNearer : FacetOrder::kSecondNearer;
  if (int s = SideOfPlane(e, a, b); s != 0) return s > 0 ? FacetOrder::kSecondNearer : FacetOrder::kFirstNearer;
  // Each straddles the other's plane: find a witness ray.
  for (int i = 0; i < 3; ++i) {
    if (InsideCone(e, b, a[i])) {
      const int s = Orient3d(b[0], b[1], b[2], a[i]) * Orient3d(b[0], b[1], b[2], e);
      if (s != 0) return s > 0 ? FacetOrder::kFirstNearer : FacetOrder::kSecondNearer;
    }
    if (InsideCone(e, a, b[i])) {
      const int s = Orient3d(a[0], a[1], a[2], b[i]) * Orient3d(a[0], a[1], a[2], e);
      if (s != 0) return s > 0 ? FacetOrder::kSecondNearer : FacetOrder::kFirstNearer;
    }
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double *p = a[i], *q = a[(i + 1) % 3], *r = b[j], *s = b[(j + 1) % 3];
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

}  // namespace xmpvo
