// SPDX-License-Identifier: Apache-2.0
#include "engine/sort/boundary_arcs.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>

#include "engine/geometry/facet_order.h"
#include "engine/geometry/predicates.h"
#include "engine/util/check.h"
#include "engine/util/parallel.h"

namespace xmpvo {

namespace {

// A view plane: image coordinates of direction q are (q.u / q.d / su, q.v / q.d / sv),
// and the frustum is the square [-1, 1]^2.
struct ViewPlane {
  Vec3 d, u, v;
  double su = 1, sv = 1;
  // The four side planes of the frustum (through the eye), inside where n.q >= 0, and
  // their widening margins.
  Vec3 side[4];
  double margin[4];
  void Finish() {
    constexpr double kWiden = 1e-9;
    side[0] = Sub(Scale(d, su), u);
    side[1] = Add(Scale(d, su), u);
    side[2] = Sub(Scale(d, sv), v);
    side[3] = Add(Scale(d, sv), v);
    for (int j = 0; j < 4; ++j) margin[j] = kWiden * Length(side[j]);
  }
};

// `lo`, `hi`: the bounding box of the facets to project.
std::vector<ViewPlane> ViewPlanes(const View& view, const Vec3& lo, const Vec3& hi) {
  std::vector<ViewPlane> planes;
  CameraFrame frame;
  if (view.camera && MakeCameraFrame(*view.camera, frame)) {
    ViewPlane p;
    p.d = frame.forward;
    p.u = frame.right;
    p.v = frame.up;
    p.su = frame.tan_half_x;
    p.sv = frame.tan_half_y;
    p.Finish();
    planes.push_back(p);
    return planes;
  }
  // One plane looking at the box when every corner is well in front of the eye (within
  // ~80 degrees of the direction to its centre): its frustum, a little wider than the
  // corners' projections, holds the projection of everything in the box. Three cube faces
  // would see most meshes from outside, with the pairs near their seams tested twice.
  const Vec3 centre = Scale(Add(lo, hi), 0.5);
  const Vec3 to_centre = Sub(centre, view.eye);
  if (Length(to_centre) > 0) {
    ViewPlane p;
    p.d = Normalize(to_centre);
    const Vec3 helper = std::abs(p.d[0]) < 0.6 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
    p.u = Normalize(Cross(p.d, helper));
    p.v = Cross(p.u, p.d);
    double su = 0, sv = 0;
    bool in_front = true;
    for (int corner = 0; corner < 8 && in_front; ++corner) {
      const Vec3 c = {corner & 1 ? hi[0] : lo[0], corner & 2 ? hi[1] : lo[1],
                      corner & 4 ? hi[2] : lo[2]};
      const Vec3 q = Sub(c, view.eye);
      const double w = Dot(q, p.d);
      in_front = w > 0.17 * Length(q);  // cos 80 degrees
      su = std::max(su, std::abs(Dot(q, p.u)) / w);
      sv = std::max(sv, std::abs(Dot(q, p.v)) / w);
    }
    if (in_front && su > 0 && sv > 0) {
      p.su = su * 1.01;
      p.sv = sv * 1.01;
      p.Finish();
      planes.push_back(p);
      return planes;
    }
  }
  // The six faces of a cube around the eye cover every direction.
  for (int axis = 0; axis < 3; ++axis)
    for (double sign : {1.0, -1.0}) {
      ViewPlane p;
      p.d = {0, 0, 0};
      p.d[axis] = sign;
      p.u = {0, 0, 0};
      p.u[(axis + 1) % 3] = 1;
      p.v = {0, 0, 0};
      p.v[(axis + 2) % 3] = 1;
      p.Finish();
      planes.push_back(p);
    }
  return planes;
}

struct Rect {
  double u0, v0, u1, v1;
  bool Overlaps(const Rect& o) const {
    return u0 <= o.u1 && o.u0 <= u1 && v0 <= o.v1 && o.v0 <= v1;
  }
};

// Bounding rectangle of the part of triangle (q0, q1, q2) (eye-relative) inside the
// plane's frustum, widened slightly so that rounding in the clip never loses a sliver.
// False when the triangle misses the frustum.
struct Projected {
  bool valid = false;  // all three vertices in front of the plane: xy below are exact-ish
  double xy[3][2];
  // For the floating-point pre-test, once per facet: unit edge normals pointing inside
  // (edge e runs from vertex e to e+1), the largest coordinate, and whether the
  // projection is too thin to judge.
  double inward[3][2];
  double scale = 1;
  bool sliver = true;
  uint32_t vertex[3];    // mesh vertices, in the order of xy
  const double* pos[3];  // and their positions (the pair loop then reads no tets)

  void SetVertices(const TetMesh& mesh, const std::array<uint32_t, 3>& v) {
    for (int k = 0; k < 3; ++k) {
      vertex[k] = v[k];
      pos[k] = mesh.position(v[k]);
    }
  }

  void Prepare() {
    scale = 1;
    for (int i = 0; i < 3; ++i) scale = std::max({scale, std::abs(xy[i][0]), std::abs(xy[i][1])});
    const double tol = 1e-9 * scale;
    const double area = (xy[1][0] - xy[0][0]) * (xy[2][1] - xy[0][1]) -
                        (xy[1][1] - xy[0][1]) * (xy[2][0] - xy[0][0]);
    sliver = !(std::abs(area) > tol * tol);
    const double sign = area > 0 ? 1.0 : -1.0;
    for (int e = 0; e < 3; ++e) {
      const double ex = xy[(e + 1) % 3][0] - xy[e][0], ey = xy[(e + 1) % 3][1] - xy[e][1];
      const double len = std::sqrt(ex * ex + ey * ey);
      if (!(len > tol)) sliver = true;
      inward[e][0] = len > 0 ? -sign * ey / len : 0;
      inward[e][1] = len > 0 ? sign * ex / len : 0;
    }
  }
};

// `qlen` are the lengths of the eye-relative vertices q.
bool ProjectedRect(const ViewPlane& p, const Vec3 q[3], const double qlen[3], Rect& rect,
                   Projected& proj) {
  // Signed distances to the four side planes, widened by a relative margin; all
  // vertices outside one plane: the triangle misses the frustum (the common case for
  // five of the six cube faces); all inside every plane: no clipping needed.
  double dist[3][4];
  bool all_inside = true;
  for (int j = 0; j < 4; ++j) {
    bool any_inside = false;
    for (int i = 0; i < 3; ++i) {
      dist[i][j] = Dot(p.side[j], q[i]) + p.margin[j] * qlen[i];
      any_inside |= dist[i][j] >= 0;
      all_inside &= dist[i][j] >= 0;
    }
    if (!any_inside) return false;
  }
  proj.valid = true;
  for (int i = 0; i < 3; ++i) {
    const double w = Dot(q[i], p.d);
    if (!(w > 1e-12 * qlen[i])) {
      proj.valid = false;
      break;
    }
    proj.xy[i][0] = Dot(q[i], p.u) / w / p.su;
    proj.xy[i][1] = Dot(q[i], p.v) / w / p.sv;
  }
  if (proj.valid) proj.Prepare();
  rect = {1e300, 1e300, -1e300, -1e300};
  auto extend = [&](double x, double y) {
    rect.u0 = std::min(rect.u0, x);
    rect.u1 = std::max(rect.u1, x);
    rect.v0 = std::min(rect.v0, y);
    rect.v1 = std::max(rect.v1, y);
  };
  if (all_inside && proj.valid) {
    for (int i = 0; i < 3; ++i) extend(proj.xy[i][0], proj.xy[i][1]);
  } else {
    // Clip against the side planes (Sutherland-Hodgman on eye-relative points).
    std::array<Vec3, 8> poly, next;
    int n = 3;
    for (int i = 0; i < 3; ++i) poly[i] = q[i];
    for (int j = 0; j < 4; ++j) {
      const Vec3& nrm = p.side[j];
      const double margin = p.margin[j];
      int m = 0;
      for (int i = 0; i < n && m < 8; ++i) {
        const Vec3& a = poly[i];
        const Vec3& b = poly[(i + 1) % n];
        const double da = Dot(nrm, a) + margin * Length(a);
        const double db = Dot(nrm, b) + margin * Length(b);
        if (da >= 0) next[m++] = a;
        if ((da >= 0) != (db >= 0) && m < 8) next[m++] = Add(a, Scale(Sub(b, a), da / (da - db)));
      }
      n = m;
      if (n == 0) return false;
      std::swap(poly, next);
    }
    for (int i = 0; i < n; ++i) {
      const double w = Dot(poly[i], p.d);
      if (!(w > 1e-300 * Length(poly[i]))) {  // grazing the eye: take the whole plane
        rect = {-1, -1, 1, 1};
        return true;
      }
      extend(Dot(poly[i], p.u) / w / p.su, Dot(poly[i], p.v) / w / p.sv);
    }
  }
  constexpr double kMargin = 1e-7;
  rect.u0 = std::max(-1.0, rect.u0 - kMargin);
  rect.v0 = std::max(-1.0, rect.v0 - kMargin);
  rect.u1 = std::min(1.0, rect.u1 + kMargin);
  rect.v1 = std::min(1.0, rect.v1 + kMargin);
  return rect.u0 <= rect.u1 && rect.v0 <= rect.v1;
}

struct Entry {
  uint32_t facet;  // index into the facet list
  Rect rect;
  Projected proj;
};

// Floating-point pre-test of two projected triangles, with a margin far above the rounding
// of the projection: -1 when their interiors are clearly disjoint, otherwise 0 and, when a
// vertex of one lies clearly inside the other, that vertex (which < 3: a's vertex inside b;
// >= 3: b's vertex which-3 inside a), or else two edges clearly crossing (which = 6 + 3i + j
// for edges a_i a_i+1 and b_j b_j+1): CompareFacets' hint, which it confirms exactly.
// A separating edge may pass through vertices the two facets share: those lie on it
// exactly. Without that, facets touching along an edge or at a vertex (neighbours on a
// cavity's silhouette) could never be cleared here and went through the full exact
// overlap test: a sizeable share of all exact comparisons (docs/design-notes.md).
int FloatPretest(const Projected& a, const Projected& b, int& which) {
  which = -1;
  if (a.sliver || b.sliver) return 0;  // no float verdict
  const double tol = 1e-9 * std::max(a.scale, b.scale);
  // Signed distances of `y`'s vertices from the edges of `x`, positive inside.
  auto distances = [](const Projected& x, const Projected& y, double d[3][3]) {
    for (int e = 0; e < 3; ++e)
      for (int i = 0; i < 3; ++i)
        d[e][i] =
            x.inward[e][0] * (y.xy[i][0] - x.xy[e][0]) + x.inward[e][1] * (y.xy[i][1] - x.xy[e][1]);
  };
  // Every vertex of y clearly outside edge e of x, or one of its end points.
  auto separates = [tol](const Projected& x, const Projected& y, const double d[3][3], int e) {
    const uint32_t p = x.vertex[e], q = x.vertex[(e + 1) % 3];
    bool strict = false;
    for (int i = 0; i < 3; ++i) {
      if (d[e][i] < -tol)
        strict = true;
      else if (y.vertex[i] != p && y.vertex[i] != q)
        return false;
    }
    return strict;
  };
  double ab[3][3], ba[3][3];
  distances(a, b, ab);
  distances(b, a, ba);
  for (int e = 0; e < 3; ++e)
    if (separates(a, b, ab, e) || separates(b, a, ba, e)) return -1;
  for (int i = 0; i < 3; ++i) {
    if (ba[0][i] > tol && ba[1][i] > tol && ba[2][i] > tol) return which = i, 0;
    if (ab[0][i] > tol && ab[1][i] > tol && ab[2][i] > tol) return which = 3 + i, 0;
  }
  // Clearly opposite signs: x > tol and y < -tol, or the reverse.
  auto opposite = [tol](double x, double y) {
    return (x > tol && y < -tol) || (x < -tol && y > tol);
  };
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int i1 = (i + 1) % 3, j1 = (j + 1) % 3;
      if (opposite(ab[i][j], ab[i][j1]) && opposite(ba[j][i], ba[j][i1]))
        return which = 6 + 3 * i + j, 0;
    }
  return 0;
}

// A box of a view plane: its region [u0,u1) x [v0,v1) (closed at 1) owns the reference
// points of the pairs tested in it, and `entries` are the facets whose rectangles touch it.
struct Box {
  Rect region;
  std::vector<uint32_t> entries;      // indices into the plane's entries
  bool last_u = true, last_v = true;  // region closed on that side (the domain's edge)
  bool Owns(double u, double v) const {
    return region.u0 <= u && (u < region.u1 || (last_u && u <= region.u1)) && region.v0 <= v &&
           (v < region.v1 || (last_v && v <= region.v1));
  }
};

// A G x G grid over the extent of the plane's projected facets (not the whole frame: a
// distant mesh covers a small part of it, and a frame-wide grid would pile it into a few
// boxes).
void GridBoxes(const std::vector<Entry>& entries, uint32_t grid, std::vector<Box>& boxes) {
  if (entries.empty()) return;
  Rect ext = entries[0].rect;
  for (const Entry& e : entries) {
    ext.u0 = std::min(ext.u0, e.rect.u0);
    ext.v0 = std::min(ext.v0, e.rect.v0);
    ext.u1 = std::max(ext.u1, e.rect.u1);
    ext.v1 = std::max(ext.v1, e.rect.v1);
  }
  const double du = (ext.u1 - ext.u0) / grid, dv = (ext.v1 - ext.v0) / grid;
  const size_t first = boxes.size();
  for (uint32_t j = 0; j < grid; ++j)
    for (uint32_t i = 0; i < grid; ++i) {
      Box b;
      b.region = {ext.u0 + du * i, ext.v0 + dv * j, i + 1 == grid ? ext.u1 : ext.u0 + du * (i + 1),
                  j + 1 == grid ? ext.v1 : ext.v0 + dv * (j + 1)};
      b.last_u = i + 1 == grid;
      b.last_v = j + 1 == grid;
      boxes.push_back(std::move(b));
    }
  // The box of a coordinate, consistent with Box::Owns (half-open, last one closed).
  auto cell = [&](double x, double lo, double d) {
    if (!(d > 0)) return 0;
    int c = std::clamp(int(std::floor((x - lo) / d)), 0, int(grid) - 1);
    while (c > 0 && x < lo + d * c) --c;  // undo rounding in the division
    while (c + 1 < int(grid) && x >= lo + d * (c + 1)) ++c;
    return c;
  };
  for (uint32_t e = 0; e < entries.size(); ++e) {
    const Rect& r = entries[e].rect;
    for (int j = cell(r.v0, ext.v0, dv); j <= cell(r.v1, ext.v0, dv); ++j)
      for (int i = cell(r.u0, ext.u0, du); i <= cell(r.u1, ext.u0, du); ++i)
        boxes[first + size_t(j) * grid + i].entries.push_back(e);
  }
}

// Splits each box of boxes[first..] holding more than `limit` facets into 2 x 2 boxes
// (closed halves of its region: a rectangle touching the split goes to both, and the
// half-open ownership keeps each pair in the one box that owns its reference point, which
// both rectangles contain), again until they hold at most `limit` or splitting stops
// helping. A graded mesh piles thousands of small facets into one box of the fixed grid,
// so most of the pair work falls in one task and a second thread barely helps; splitting
// lets the threads share it, leaves the other meshes unchanged, and the exact limit
// matters little (docs/design-notes.md).
void SplitCrowdedBoxes(const std::vector<Entry>& entries, size_t first, size_t limit,
                       std::vector<Box>& boxes) {
  std::vector<Box> out;
  out.reserve(boxes.size() - first);
  std::vector<Box> stack;
  for (size_t b = first; b < boxes.size(); ++b) {
    stack.push_back(std::move(boxes[b]));
    while (!stack.empty()) {
      Box box = std::move(stack.back());
      stack.pop_back();
      const Rect& g = box.region;
      const double um = 0.5 * (g.u0 + g.u1), vm = 0.5 * (g.v0 + g.v1);
      if (box.entries.size() <= limit || !(um > g.u0 && um < g.u1 && vm > g.v0 && vm < g.v1)) {
        out.push_back(std::move(box));
        continue;
      }
      Box child[4];  // (u, v) halves: 0 = low u low v, 1 = high u low v, 2, 3 = high v
      for (int c = 0; c < 4; ++c) {
        const bool hu = c & 1, hv = c & 2;
        child[c].region = {hu ? um : g.u0, hv ? vm : g.v0, hu ? g.u1 : um, hv ? g.v1 : vm};
        child[c].last_u = hu && box.last_u;
        child[c].last_v = hv && box.last_v;
      }
      size_t largest = 0;
      for (int c = 0; c < 4; ++c) {
        const Rect& cr = child[c].region;
        for (uint32_t e : box.entries) {
          const Rect& r = entries[e].rect;
          if (r.u0 <= cr.u1 && r.u1 >= cr.u0 && r.v0 <= cr.v1 && r.v1 >= cr.v0)
            child[c].entries.push_back(e);
        }
        largest = std::max(largest, child[c].entries.size());
      }
      // Facets spanning the split: the children would not be smaller.
      if (largest > box.entries.size() * 9 / 10) {
        out.push_back(std::move(box));
        continue;
      }
      for (int c = 4; c-- > 0;) stack.push_back(std::move(child[c]));  // child 0 first out
    }
  }
  boxes.resize(first);
  for (Box& b : out) boxes.push_back(std::move(b));
}

// k-d split of the plane until boxes hold at most kLeaf facets (or splitting stops
// helping): the paper's fixed grid puts 73,450 facets of a graded mesh in one box.
void AdaptiveBoxes(const std::vector<Entry>& entries, std::vector<Box>& boxes) {
  constexpr size_t kLeaf = 48;
  struct Node {
    Rect region;
    std::vector<uint32_t> entries;
    int depth;
  };
  std::vector<Node> stack;
  Node root{{-1, -1, 1, 1}, {}, 0};
  for (uint32_t e = 0; e < entries.size(); ++e) root.entries.push_back(e);
  stack.push_back(std::move(root));
  std::vector<Box> leaves;
  while (!stack.empty()) {
    Node node = std::move(stack.back());
    stack.pop_back();
    const Rect& g = node.region;
    bool split = false;
    if (node.entries.size() > kLeaf && node.depth < 40) {
      const bool along_u = (g.u1 - g.u0) >= (g.v1 - g.v0);
      std::vector<double> centres;
      centres.reserve(node.entries.size());
      for (uint32_t e : node.entries) {
        const Rect& r = entries[e].rect;
        centres.push_back(along_u ? 0.5 * (r.u0 + r.u1) : 0.5 * (r.v0 + r.v1));
      }
      std::nth_element(centres.begin(), centres.begin() + centres.size() / 2, centres.end());
      double s = centres[centres.size() / 2];
      const double lo = along_u ? g.u0 : g.v0, hi = along_u ? g.u1 : g.v1;
      if (!(s > lo && s < hi)) s = 0.5 * (lo + hi);
      Node a{g, {}, node.depth + 1}, b{g, {}, node.depth + 1};
      (along_u ? a.region.u1 : a.region.v1) = s;
      (along_u ? b.region.u0 : b.region.v0) = s;
      for (uint32_t e : node.entries) {
        const Rect& r = entries[e].rect;
        const double r0 = along_u ? r.u0 : r.v0, r1 = along_u ? r.u1 : r.v1;
        if (r0 <= s) a.entries.push_back(e);
        if (r1 >= s) b.entries.push_back(e);
      }
      // Stop when facets span the split: the children would not be smaller.
      if (std::max(a.entries.size(), b.entries.size()) < node.entries.size() * 9 / 10 + 1) {
        split = true;
        stack.push_back(std::move(b));
        stack.push_back(std::move(a));
      }
    }
    if (!split) {
      Box leaf{node.region, std::move(node.entries)};
      leaf.last_u = node.region.u1 >= 1.0;
      leaf.last_v = node.region.v1 >= 1.0;
      leaves.push_back(std::move(leaf));
    }
  }
  // Deterministic box order: by region corner.
  std::sort(leaves.begin(), leaves.end(), [](const Box& x, const Box& y) {
    return x.region.v0 != y.region.v0 ? x.region.v0 < y.region.v0 : x.region.u0 < y.region.u0;
  });
  for (Box& b : leaves) boxes.push_back(std::move(b));
}

// Filter (b)'s set of cell pairs already related in one box: open addressing with linear
// probing (a box relates at most a few thousand pairs; std::unordered_set allocated a node
// per pair, a measurable share of a sort: docs/design-notes.md). Keys are never ~0.
class PairSet {
 public:
  bool Contains(uint64_t key) const {
    if (slots_.empty()) return false;
    for (size_t i = Slot(key);; i = (i + 1) & mask_) {
      if (slots_[i] == key) return true;
      if (slots_[i] == kEmpty) return false;
    }
  }
  void Insert(uint64_t key) {
    if (2 * (size_ + 1) > slots_.size()) Grow();
    for (size_t i = Slot(key);; i = (i + 1) & mask_) {
      if (slots_[i] == key) return;
      if (slots_[i] == kEmpty) {
        slots_[i] = key;
        ++size_;
        return;
      }
    }
  }

 private:
  static constexpr uint64_t kEmpty = ~uint64_t(0);
  // Fibonacci hashing: the top bits of the product depend on every bit of the key.
  size_t Slot(uint64_t key) const { return size_t((key * 0x9E3779B97F4A7C15ull) >> shift_); }
  void Grow() {
    std::vector<uint64_t> old = std::move(slots_);
    slots_.assign(old.empty() ? 64 : 2 * old.size(), kEmpty);
    mask_ = slots_.size() - 1;
    shift_ = 64 - std::countr_zero(slots_.size());
    size_ = 0;
    for (uint64_t k : old)
      if (k != kEmpty) Insert(k);
  }
  std::vector<uint64_t> slots_;
  size_t mask_ = 0, size_ = 0;
  int shift_ = 63;
};

}  // namespace

BoundaryArcFinder::BoundaryArcFinder(const TetMesh& mesh, const Topology& topo) : mesh_(mesh) {
  for (uint32_t i = 0; i < topo.num_boundary_facets(); ++i)
    if (!topo.boundary_on_hull[i]) facets_.push_back(topo.boundary_facets[i]);
  bool first = true;
  for (uint32_t f : facets_)
    for (uint32_t v : FacetVertices(mesh, f))
      for (int k = 0; k < 3; ++k) {
        const double x = mesh.position(v)[k];
        lo_[k] = first || x < lo_[k] ? x : lo_[k];
        hi_[k] = first || x > hi_[k] ? x : hi_[k];
        if (k == 2) first = false;
      }
}

void BoundaryArcFinder::Facing(const Vec3& eye, std::vector<int8_t>& facing,
                               const std::vector<uint8_t>* visible) const {
  const uint32_t nf = uint32_t(facets_.size());
  facing.resize(nf);
  ParallelFor<uint32_t>(0, nf, 1024, [&](uint32_t i) {
    if (visible && !(*visible)[facets_[i] >> 2]) {
      facing[i] = kFacingOutside;
      return;
    }
    const auto v = FacetVertices(mesh_, facets_[i]);
    facing[i] = int8_t(
        Orient3d(mesh_.position(v[0]), mesh_.position(v[1]), mesh_.position(v[2]), eye.data()));
  });
}

std::vector<uint32_t> BoundaryArcFinder::Targets(const std::vector<int8_t>& facing) const {
  // facets_ are in increasing order (4t+k), so their cells are too: repeats are adjacent.
  std::vector<uint32_t> cells;
  for (uint32_t i = 0; i < facets_.size(); ++i)
    if (facing[i] < 0 && (cells.empty() || cells.back() != facets_[i] >> 2))
      cells.push_back(facets_[i] >> 2);
  return cells;
}

void BoundaryArcFinder::Find(const View& view, const std::vector<int8_t>& facing, PairSearch search,
                             uint32_t grid, std::vector<std::pair<uint32_t, uint32_t>>& arcs,
                             SortStats& stats, uint32_t box_limit,
                             const std::vector<uint8_t>* visible) const {
  const uint32_t nf = uint32_t(facets_.size());
  if (nf == 0) return;
  XMPVO_CHECK_EQ(facing.size(), size_t(nf));
  const double* eye = view.eye.data();

  // The planes' entries and boxes.
  std::vector<ViewPlane> planes;
  std::vector<std::vector<Entry>> plane_entries;
  std::vector<Box> boxes;
  std::vector<uint32_t> box_plane;
  if (search == PairSearch::kBrute) {
    // The reference compares every facet: a Facing that skipped some does not fit it.
    for (int8_t f : facing) XMPVO_CHECK(f != kFacingOutside);
    plane_entries.emplace_back();
    Box all{{-1, -1, 1, 1}, {}};
    for (uint32_t i = 0; i < nf; ++i)
      if (facing[i] != 0) {
        all.entries.push_back(uint32_t(plane_entries[0].size()));
        Entry e{i, {-1, -1, 1, 1}, {}};
        e.proj.SetVertices(mesh_, FacetVertices(mesh_, facets_[i]));
        plane_entries[0].push_back(e);
      }
    boxes.push_back(std::move(all));
    box_plane.push_back(0);
  } else {
    planes = ViewPlanes(view, lo_, hi_);
    const size_t np = planes.size();
    plane_entries.resize(np);
    // A cell CellsInFrustum found outside the camera's frustum has all four vertices
    // outside one side plane by a margin (1e-9 |q|_1 (1 + |side|)) above ProjectedRect's
    // (1e-9 |side| |q|), so ProjectedRect would find its facets outside that same plane:
    // they are skipped without projecting them. The plane is the camera's own (the same
    // side vectors) only when the view's eye is the camera's.
    const bool use_visible = visible && view.camera && planes.size() == 1 &&
                             view.camera->eye == view.eye;
    // The entries of each block of facets, per plane, in facet order; blocks are
    // concatenated in order (the entries are then those of a loop over all facets).
    constexpr uint32_t kChunk = 512;
    const uint32_t chunks = (nf + kChunk - 1) / kChunk;
    std::vector<std::vector<Entry>> chunk_entries(size_t(chunks) * np);
    ParallelFor<uint32_t>(0, chunks, 1, [&](uint32_t k) {
      const uint32_t end = std::min(nf, (k + 1) * kChunk);
      for (uint32_t i = k * kChunk; i < end; ++i) {
        if (facing[i] == 0) continue;
        if (use_visible && !(*visible)[facets_[i] >> 2]) continue;
        XMPVO_CHECK(facing[i] != kFacingOutside);  // a Facing for another view
        const auto v = FacetVertices(mesh_, facets_[i]);
        Vec3 q[3];
        double qlen[3];
        for (int j = 0; j < 3; ++j) {
          for (int c = 0; c < 3; ++c) q[j][c] = mesh_.position(v[j])[c] - eye[c];
          qlen[j] = Length(q[j]);
        }
        for (size_t p = 0; p < np; ++p) {
          Entry e;
          e.facet = i;
          e.proj.SetVertices(mesh_, v);
          if (ProjectedRect(planes[p], q, qlen, e.rect, e.proj))
            chunk_entries[size_t(k) * np + p].push_back(e);
        }
      }
    });
    std::vector<uint8_t> seen(nf, 0);
    for (size_t p = 0; p < np; ++p) {
      size_t count = 0;
      for (uint32_t k = 0; k < chunks; ++k) count += chunk_entries[size_t(k) * np + p].size();
      plane_entries[p].reserve(count);
      for (uint32_t k = 0; k < chunks; ++k)
        for (const Entry& e : chunk_entries[size_t(k) * np + p]) {
          plane_entries[p].push_back(e);
          seen[e.facet] = 1;
        }
      if (search == PairSearch::kAdaptive)
        AdaptiveBoxes(plane_entries[p], boxes);
      else {
        const size_t first = boxes.size();
        GridBoxes(plane_entries[p], grid, boxes);
        if (box_limit > 0) SplitCrowdedBoxes(plane_entries[p], first, box_limit, boxes);
      }
      box_plane.resize(boxes.size(), uint32_t(p));
    }
    for (uint32_t i = 0; i < nf; ++i) stats.skipped_facets += facing[i] != 0 && !seen[i];
  }
  stats.boxes += uint32_t(boxes.size());
  for (const Box& b : boxes)
    stats.max_box_facets = std::max(stats.max_box_facets, uint32_t(b.entries.size()));

  // Each box is an independent task; results are merged in box order.
  struct BoxResult {
    std::vector<std::pair<uint32_t, uint32_t>> arcs;
    uint64_t tested = 0, undecided = 0;
  };
  std::vector<BoxResult> results(boxes.size());
  // Largest boxes first, so one heavy box does not start last.
  std::vector<uint32_t> schedule(boxes.size());
  for (uint32_t i = 0; i < schedule.size(); ++i) schedule[i] = i;
  std::stable_sort(schedule.begin(), schedule.end(), [&](uint32_t a, uint32_t b) {
    return boxes[a].entries.size() > boxes[b].entries.size();
  });
  ParallelFor<size_t>(0, schedule.size(), 1, [&](size_t s) {
    const uint32_t bi = schedule[s];
    const Box& box = boxes[bi];
    const std::vector<Entry>& entries = plane_entries[box_plane[bi]];
    BoxResult& out = results[bi];
    // The box's facets split by facing, each side packed with its cell and sorted by the
    // rectangles' left edge.
    struct Local {
      Rect rect;
      uint32_t cell, entry;
    };
    std::vector<Local> back, front;
    for (uint32_t e : box.entries) {
      const Entry& x = entries[e];
      (facing[x.facet] < 0 ? back : front).push_back({x.rect, facets_[x.facet] >> 2, e});
    }
    if (back.empty() || front.empty()) return;
    auto by_left = [](const Local& x, const Local& y) { return x.rect.u0 < y.rect.u0; };
    std::stable_sort(back.begin(), back.end(), by_left);
    std::stable_sort(front.begin(), front.end(), by_left);
    PairSet resolved;
    // A pair whose rectangles overlap along u.
    auto test = [&](const Local& lb, const Local& lg) {
      if (lg.rect.v0 > lb.rect.v1 || lg.rect.v1 < lb.rect.v0) return;  // filter (a)
      const uint32_t cb = lb.cell, cg = lg.cell;
      if (cb == cg) return;  // filter (c)
      if (search != PairSearch::kBrute &&
          !box.Owns(std::max(lb.rect.u0, lg.rect.u0), std::max(lb.rect.v0, lg.rect.v0)))
        return;  // the pair is tested in the box owning its reference point
      const uint64_t key = (uint64_t(cg) << 32) | cb;
      if (resolved.Contains(key)) return;  // filter (b)
      const Entry& b = entries[lb.entry];
      const Entry& g = entries[lg.entry];
      ++out.tested;
      int hint = -1;
      if (b.proj.valid && g.proj.valid && FloatPretest(b.proj, g.proj, hint) < 0) return;
      const FacetOrder order =
          CompareFacets(eye, b.proj.pos, g.proj.pos, hint, facing[b.facet], facing[g.facet]);
      if (order == FacetOrder::kFirstNearer) {
        out.arcs.push_back({cg, cb});  // a void between: the farther cell first
        resolved.Insert(key);
      } else if (order == FacetOrder::kSecondNearer) {
        resolved.Insert(key);  // the mesh between them orders them already
      } else if (order == FacetOrder::kUndecided) {
        ++out.undecided;
      }
    };
    // Sweep along u: each pair overlapping along u is met once, from the rectangle that
    // starts first (the other one's left edge lies within its span). The scan it replaced
    // (per back-facing facet, every front-facing one left of its right edge) met several
    // times more pairs than overlap, and this pair loop is faster (docs/design-notes.md).
    size_t i = 0, j = 0;
    while (i < back.size() && j < front.size()) {
      if (back[i].rect.u0 <= front[j].rect.u0) {
        const Local& lb = back[i++];
        for (size_t k = j; k < front.size() && front[k].rect.u0 <= lb.rect.u1; ++k)
          test(lb, front[k]);
      } else {
        const Local& lg = front[j++];
        for (size_t k = i; k < back.size() && back[k].rect.u0 <= lg.rect.u1; ++k) test(back[k], lg);
      }
    }
  });
  for (const BoxResult& r : results) {
    arcs.insert(arcs.end(), r.arcs.begin(), r.arcs.end());
    stats.facet_pairs_tested += r.tested;
    stats.undecided_pairs += r.undecided;
  }
}

}  // namespace xmpvo
