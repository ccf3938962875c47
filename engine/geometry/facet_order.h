// SPDX-License-Identifier: Apache-2.0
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
  kUndecided,     // the triangles intersect, or overlap in one plane with the same orientation
                  // (corrupt)
};

// Triangles a = (a0,a1,a2), b = (b0,b1,b2), oriented with their outward normals; neither
// may have the eye in its plane. Overlap is shown by a witness ray (a vertex of one strictly
// inside the other's view cone, or a proper crossing of two edges seen from the eye), or
// refuted by a separating plane through the eye (planes through the eye and an edge of
// either triangle or a vertex of each: exact for two convex cones with a common apex).
// Depth: the witness, checked against the side of one triangle relative to the other's
// plane. Triangles that each straddle the other's plane are undecided when witnesses
// disagree (they intersect). Coincident facets of opposite orientation (a crack of zero
// width) are ordered by facing: the back-facing one is nearer. `hint`, when 0..5, names a
// vertex (a0..a2, then b0..b2) a floating-point search found inside the other cone; when
// 6..14, a pair of edges it found crossing, a_i a_i+1 and b_j b_j+1 with hint = 6 + 3i + j.
// A hint is only a proposal: it is confirmed exactly, and a wrong one costs time only.
// `facing_a`, `facing_b`, when not 0, are Orient3d(a0, a1, a2, eye) and
// Orient3d(b0, b1, b2, eye), already known to the caller (XMPVO computes each facet's
// facing once per view).
FacetOrder CompareFacets(const double* eye, const double* const a[3], const double* const b[3],
                         int hint = -1, int facing_a = 0, int facing_b = 0);

}  // namespace xmpvo
