// Depth order of two triangles as seen from an eye, decided exactly from Orient3d signs.
// This is the test behind XMPVO's boundary arcs: a back-facing boundary facet and a
// front-facing one whose projections overlap, with the back-facing one nearer, have a
// void between them along some ray, so the farther cell must be drawn first.
#pragma once

namespace xmpvo {

enum class FacetOrder {
  kDisjoint,      // no ray from the eye meets the interiors of both
  kFirstNearer,   // some ray meets both, the first triangle nearer (on every such ray)
  kSecondNearer,  // ... the second nearer
  kUndecided,     // the triangles touch or intersect where they overlap (corrupt data)
};

// Triangles a = (a0,a1,a2), b = (b0,b1,b2); neither may have the eye in its plane.
// Overlap: a separating plane through the eye is searched among the planes through the
// eye and an edge of either triangle, or a vertex of each (exact for two convex cones with
// a common apex). Depth: the side of one triangle relative to the other's plane, or, when
// each straddles the other's plane, a witness ray (a vertex inside the other's cone, or a
// crossing of edges seen from the eye).
FacetOrder CompareFacets(const double* eye, const double* const a[3], const double* const b[3]);

// The exact check of a witness found by a floating-point search: when point x lies
// strictly inside the cone from the eye over triangle t, +1 if x is nearer than t along
// that ray and -1 if farther; 0 when x is not strictly inside or touches t.
int VertexDepthInCone(const double* eye, const double* const t[3], const double* x);

}  // namespace xmpvo
