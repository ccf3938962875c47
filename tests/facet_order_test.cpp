// SPDX-License-Identifier: Apache-2.0
// CompareFacets on hand-made triangles: one behind the other, side by side, folded along a
// shared edge, crossing as an X, touching and intersecting; every answer must swap with
// the arguments, ignore the vertex order, and survive exact translations and scalings.
// All coordinates are multiples of 1/16 below 32, so translating by 1e6 and scaling by
// 2^-20 are exact and must not change any answer.
#include "engine/geometry/facet_order.h"

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "engine/geometry/camera.h"
#include "engine/geometry/predicates.h"

namespace xmpvo {
namespace {

struct Tri {
  std::array<Vec3, 3> p;
};

std::string Name(FacetOrder o) {
  switch (o) {
    case FacetOrder::kDisjoint:
      return "disjoint";
    case FacetOrder::kFirstNearer:
      return "first nearer";
    case FacetOrder::kSecondNearer:
      return "second nearer";
    case FacetOrder::kUndecided:
      return "undecided";
  }
  return "?";
}

FacetOrder Swapped(FacetOrder o) {
  if (o == FacetOrder::kFirstNearer) return FacetOrder::kSecondNearer;
  if (o == FacetOrder::kSecondNearer) return FacetOrder::kFirstNearer;
  return o;
}

// Shared vertices are passed as the same pointer, as the sorter does for mesh facets;
// `shared` lists (i, j) with a.p[i] == b.p[j].
FacetOrder Compare(const Vec3& eye, const Tri& a, const Tri& b,
                   const std::vector<std::pair<int, int>>& shared = {}) {
  const double* pa[3] = {a.p[0].data(), a.p[1].data(), a.p[2].data()};
  const double* pb[3] = {b.p[0].data(), b.p[1].data(), b.p[2].data()};
  for (const auto& [i, j] : shared) pb[j] = pa[i];
  const FacetOrder plain = CompareFacets(eye.data(), pa, pb);
  // The sorter's fast path passes the facings it knows and a vertex or edge-crossing hint
  // from its float search; a hint is only a suggestion, so every hint must give the same
  // answer.
  const int fa = Orient3d(pa[0], pa[1], pa[2], eye.data());
  const int fb = Orient3d(pb[0], pb[1], pb[2], eye.data());
  for (int hint = -1; hint < 15; ++hint)  // none, vertices 0..5, edge pairs 6..14
    EXPECT_EQ(Name(CompareFacets(eye.data(), pa, pb, hint, fa, fb)), Name(plain))
        << "hint " << hint;
  return plain;
}

Tri Map(const Tri& t, double scale, const Vec3& shift) {
  Tri r;
  for (int i = 0; i < 3; ++i) r.p[i] = Add(Scale(t.p[i], scale), shift);
  return r;
}

// Vertex order k: 0..2 cyclic rotations, 3..5 the same reversed.
Tri Permuted(const Tri& t, int k) {
  Tri r;
  for (int i = 0; i < 3; ++i) r.p[i] = t.p[k < 3 ? (i + k) % 3 : (k - i) % 3];
  return r;
}

// The answer for (a, b) is `expected`, (b, a) gives the swapped answer, and so do every
// vertex order, exact translations and scalings, and (with `shared`) distinct pointers to
// equal coordinates. With `oriented` (coplanar cases, where the facing of each triangle
// decides), reversing one triangle is not tried, and reversing both or reflecting the
// scene through a point (which turns every facing around) must swap the answer.
// One failure per case, naming the first few variants that differ.
void ExpectOrder(const std::string& what, const Vec3& eye, const Tri& a, const Tri& b,
                 FacetOrder expected, const std::vector<std::pair<int, int>>& shared = {},
                 bool oriented = false) {
  std::vector<std::string> wrong;
  auto check = [&](FacetOrder got, FacetOrder want, const std::string& variant) {
    if (got != want) wrong.push_back(variant + ": " + Name(got) + " instead of " + Name(want));
  };
  std::vector<std::pair<int, int>> swapped_shared;
  for (const auto& [i, j] : shared) swapped_shared.push_back({j, i});
  check(Compare(eye, a, b, shared), expected, "as given");
  check(Compare(eye, b, a, swapped_shared), Swapped(expected), "swapped");
  if (!shared.empty()) check(Compare(eye, a, b), expected, "equal coordinates, distinct pointers");
  for (int ka = 0; ka < 6; ++ka)
    for (int kb : {0, 1, 5}) {
      const bool ra = ka >= 3, rb = kb >= 3;
      if (oriented && ra != rb) continue;
      check(Compare(eye, Permuted(a, ka), Permuted(b, kb)),
            oriented && ra ? Swapped(expected) : expected,
            "vertex orders " + std::to_string(ka) + ", " + std::to_string(kb));
    }
  const struct {
    double scale;
    Vec3 shift;
    const char* what;
  } maps[] = {{1, {1e6, 1e6, 1e6}, "translated by 1e6"},
              {1, {-1e6, 3e6, 1e6}, "translated by (-1e6, 3e6, 1e6)"},
              {0x1p-20, {0, 0, 0}, "scaled by 2^-20"},
              {0x1p-20, {1, -2, 0.5}, "scaled by 2^-20 and translated"},
              {-1, {0, 0, 0}, "point reflection"}};
  for (const auto& m : maps) {
    const Vec3 e = Add(Scale(eye, m.scale), m.shift);
    const FacetOrder want = oriented && m.scale < 0 ? Swapped(expected) : expected;
    check(Compare(e, Map(a, m.scale, m.shift), Map(b, m.scale, m.shift)), want, m.what);
    check(Compare(e, Map(b, m.scale, m.shift), Map(a, m.scale, m.shift)), Swapped(want),
          std::string(m.what) + ", swapped");
  }
  std::string text;
  for (size_t i = 0; i < wrong.size() && i < 3; ++i) text += "\n  " + wrong[i];
  EXPECT_TRUE(wrong.empty()) << what << ": " << wrong.size() << " variants differ:" << text;
}

const Vec3 kAbove{0, 0, 10}, kBelow{0, 0, -10};

TEST(FacetOrder, ParallelOneBehindTheOther) {
  const Tri near{{{{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}}}};
  const Tri far{{{{-2, -2, -1}, {2, -2, -1}, {0, 2, -1}}}};
  ExpectOrder("near first", kAbove, near, far, FacetOrder::kFirstNearer);
  ExpectOrder("far first", kAbove, far, near, FacetOrder::kSecondNearer);
  // A small one entirely inside the other's shadow, and one only partly overlapping.
  const Tri small{{{{-0.25, -0.25, -3}, {0.25, -0.25, -3}, {0, 0.25, -3}}}};
  ExpectOrder("small behind", kAbove, near, small, FacetOrder::kFirstNearer);
  const Tri partly{{{{0.5, 0, -1}, {4, 0, -1}, {2, 3, -1}}}};
  ExpectOrder("partly behind", kAbove, near, partly, FacetOrder::kFirstNearer);
}

TEST(FacetOrder, EyeBehindBoth) {
  const Tri upper{{{{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}}}};
  const Tri lower{{{{-2, -2, -1}, {2, -2, -1}, {0, 2, -1}}}};
  ExpectOrder("seen from below", kBelow, upper, lower, FacetOrder::kSecondNearer);
  ExpectOrder("seen from the side of z", Vec3{0.5, 0.25, -9}, lower, upper,
              FacetOrder::kFirstNearer);
}

TEST(FacetOrder, NearlyTouchingParallelTriangles) {
  // 2^-30 apart: the float filter cannot tell after the translation by 1e6 (its ulp is
  // 2^-33 there, the error bound far larger), so the exact path must.
  const Tri a{{{{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}}}};
  const Tri b{{{{-2, -2, -0x1p-30}, {2, -2, -0x1p-30}, {0, 2, -0x1p-30}}}};
  ExpectOrder("a just above b", kAbove, a, b, FacetOrder::kFirstNearer);
  ExpectOrder("a just above b, from below", kBelow, a, b, FacetOrder::kSecondNearer);
}

TEST(FacetOrder, SideBySide) {
  const Tri left{{{{-3, -1, 0}, {-1, -1, 0}, {-2, 1, 0}}}};
  const Tri right{{{{1, -1, 0}, {3, -1, 0}, {2, 1, 0}}}};
  ExpectOrder("same plane", kAbove, left, right, FacetOrder::kDisjoint);
  const Tri right_deeper{{{{2, -1, -1}, {4, -1, -1}, {3, 1, -1}}}};
  ExpectOrder("different depths", kAbove, left, right_deeper, FacetOrder::kDisjoint);
  // Separated only by the plane through the eye and a's hypotenuse, though the bounding
  // boxes of the projections overlap.
  const Tri diag_a{{{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}}}};
  const Tri diag_b{{{{1.25, 1.25, 0}, {3, 1.25, -0.5}, {1.25, 3, -0.5}}}};
  ExpectOrder("across the hypotenuse", kAbove, diag_a, diag_b, FacetOrder::kDisjoint);
  // Far apart in depth, off axis, with identical projections: one hides the other exactly.
  const Tri high{{{{4, 0, 5}, {5, 0, 5}, {4.5, 1, 5}}}};
  const Tri low{{{{8, 0, 0}, {10, 0, 0}, {9, 2, 0}}}};
  ExpectOrder("in line, off axis", kAbove, high, low, FacetOrder::kFirstNearer);
}

TEST(FacetOrder, SharedEdgeFolded) {
  // A ridge seen from above: the two halves project on either side of the edge.
  const Tri roof_l{{{{0, -1, 0}, {0, 1, 0}, {-2, 0, -1}}}};
  const Tri roof_r{{{{0, -1, 0}, {0, 1, 0}, {2, 0, -1}}}};
  ExpectOrder("ridge from above", kAbove, roof_l, roof_r, FacetOrder::kDisjoint, {{0, 0}, {1, 1}});
  // A fold closed past the vertical: b (hanging under a) projects inside a.
  const Tri a{{{{0, -1, 0}, {0, 1, 0}, {2, 0, 0}}}};
  const Tri b{{{{0, -1, 0}, {0, 1, 0}, {1, 0, -2}}}};
  ExpectOrder("fold from above", kAbove, a, b, FacetOrder::kFirstNearer, {{0, 0}, {1, 1}});
  ExpectOrder("fold from below", kBelow, a, b, FacetOrder::kSecondNearer, {{0, 0}, {1, 1}});
  // A valley seen from above, both halves rising away from the shared edge: disjoint.
  const Tri valley_l{{{{0, -1, 0}, {0, 1, 0}, {-2, 0, 1}}}};
  const Tri valley_r{{{{0, 1, 0}, {0, -1, 0}, {2, 0, 1}}}};
  ExpectOrder("valley from above", kAbove, valley_l, valley_r, FacetOrder::kDisjoint,
              {{0, 1}, {1, 0}});
}

TEST(FacetOrder, CrossingWithoutTouching) {
  // Two thin tilted triangles crossing as an X in projection: each straddles the other's
  // plane, no vertex of either lies in the other's cone, and at the crossing a is 1 above b.
  // a lies in z = 0.5 - 0.5 x, b in z = -0.5 + 0.5 y; the planes meet on x + y = 2, where
  // neither triangle reaches the other.
  const Tri a{{{{-2, -0.1875, 1.5}, {-2, 0.1875, 1.5}, {3, 0, -1}}}};
  const Tri b{{{{-0.1875, -2, -1.5}, {0.1875, -2, -1.5}, {0, 3, 1}}}};
  ExpectOrder("X, a above", kAbove, a, b, FacetOrder::kFirstNearer);
  ExpectOrder("X, from below", kBelow, a, b, FacetOrder::kSecondNearer);
  // The same with the offsets reversed: b above at the crossing.
  const Tri a2{{{{-2, -0.1875, 0.5}, {-2, 0.1875, 0.5}, {3, 0, -2}}}};   // z = -0.5 - 0.5 x
  const Tri b2{{{{-0.1875, -2, -0.5}, {0.1875, -2, -0.5}, {0, 3, 2}}}};  // z = 0.5 + 0.5 y
  ExpectOrder("X, b above", kAbove, a2, b2, FacetOrder::kSecondNearer);
}

TEST(FacetOrder, IntersectingIsUndecided) {
  // pierce crosses big's interior along y = 0, |x| <= 1/2: its part with y > 0 is above
  // big (nearer the eye, e.g. at (0, 0.5, 0.5)), its part with y < 0 below, so neither is
  // nearer on every ray through both.
  const Tri big{{{{-4, -4, 0}, {4, -4, 0}, {0, 4, 0}}}};
  const Tri pierce{{{{-1, -1, -1}, {1, -1, -1}, {0, 1, 1}}}};
  ExpectOrder("piercing", kAbove, big, pierce, FacetOrder::kUndecided);
  // Thin slivers crossing each other in an X whose planes meet right at the crossing.
  const Tri a{{{{-2, -0.1875, 1}, {-2, 0.1875, 1}, {2, 0, -1}}}};   // z = -x / 2
  const Tri b{{{{-0.1875, -2, -1}, {0.1875, -2, -1}, {0, 2, 1}}}};  // z = y / 2
  ExpectOrder("X through each other", kAbove, a, b, FacetOrder::kUndecided);
}

TEST(FacetOrder, CoplanarSameOrientationIsUndecided) {
  // Overlapping in one plane, both facing the same way: two cells would overlap (corrupt).
  const Tri big{{{{-4, -4, 0}, {4, -4, 0}, {0, 4, 0}}}};       // normal +z
  const Tri coplanar{{{{-1, -1, 0}, {3, -1, 0}, {1, 2, 0}}}};  // normal +z
  ExpectOrder("coplanar overlap", kAbove, big, coplanar, FacetOrder::kUndecided, {}, true);
  ExpectOrder("coplanar overlap from below", kBelow, big, coplanar, FacetOrder::kUndecided, {},
              true);
}

TEST(FacetOrder, CoplanarOppositeOrientationIsACrack) {
  // The two halves of a square split along different diagonals, as on the two sides of a
  // non-conforming crack: half1's normal is -z, half2's +z, so their cells lie above and
  // below the plane. From above half1 is back-facing (its cell between the eye and the
  // crack): half1 is nearer; from below half2 is.
  const Tri half1{{{{2, 0, 0}, {0, 2, 0}, {2, 2, 0}}}};
  const Tri half2{{{{0, 0, 0}, {2, 2, 0}, {0, 2, 0}}}};
  ExpectOrder("halves from above", kAbove, half1, half2, FacetOrder::kFirstNearer, {{2, 1}, {1, 2}},
              true);
  ExpectOrder("halves from below", kBelow, half1, half2, FacetOrder::kSecondNearer,
              {{2, 1}, {1, 2}}, true);
  // A small facing-down triangle inside a big facing-up one, no shared vertex.
  const Tri big{{{{-4, -4, 0}, {4, -4, 0}, {0, 4, 0}}}};   // normal +z
  const Tri down{{{{-1, -1, 0}, {1, 2, 0}, {3, -1, 0}}}};  // normal -z
  ExpectOrder("inside, from above", kAbove, big, down, FacetOrder::kSecondNearer, {}, true);
  ExpectOrder("inside, from the side", Vec3{7, 1, 2}, big, down, FacetOrder::kSecondNearer, {},
              true);
  ExpectOrder("inside, from below", kBelow, big, down, FacetOrder::kFirstNearer, {}, true);
}

TEST(FacetOrder, TouchingOnlyAtTheBoundaryOfTheOverlap) {
  // b hangs below big from an edge lying inside big: every ray through both interiors meets
  // big first; where they touch (b's edge) is the boundary of the overlap. The header allows
  // either answer there, but never the wrong order or disjoint.
  const Tri big{{{{-4, -4, 0}, {4, -4, 0}, {0, 4, 0}}}};
  const Tri hanging{{{{-1, 0, 0}, {1, 0, 0}, {0, -1, -1}}}};
  for (const Vec3& eye : {kAbove, Vec3{0.25, 0.5, 7}}) {
    const FacetOrder o = Compare(eye, big, hanging);
    EXPECT_TRUE(o == FacetOrder::kFirstNearer || o == FacetOrder::kUndecided) << Name(o);
    EXPECT_EQ(Name(Compare(eye, hanging, big)), Name(Swapped(o)));
  }
  const Tri point_down{{{{-1, -1, -2}, {1, -1, -2}, {0, 0, 0}}}};  // touches big at one point
  const FacetOrder o = Compare(kAbove, big, point_down);
  EXPECT_TRUE(o == FacetOrder::kFirstNearer || o == FacetOrder::kUndecided) << Name(o);
}

}  // namespace
}  // namespace xmpvo
