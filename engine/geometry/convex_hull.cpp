// SPDX-License-Identifier: Apache-2.0
// TrianglesOnConvexHull in two steps:
//  1. The exact convex hull of the triangles' vertices by quickhull: every decision is an
//     Orient3d sign (a point is outside a hull triangle iff Orient3d > 0; coplanar counts
//     as inside, so points on hull faces never become hull vertices). Floating point only
//     picks which outside point to add next (the farthest, which empties conflict lists
//     fastest). Points are first renumbered along a Morton curve for locality.
//  2. Hull triangles are grouped into planes (exactly coplanar neighbours). A mesh
//     triangle is on the hull iff its three vertices lie exactly on one hull plane and it
//     faces the same way as that plane (Orient3d against a point strictly inside). The
//     candidate planes of a triangle with a hull vertex are those of the hull faces around
//     that vertex (and a triangle equal to a hull face needs no predicate at all). For the
//     others (tiles inside hull faces, e.g. a tetrahedralized box) candidates come from
//     hashing the float unit normal into a grid of direction cells, searching every cell
//     within a rigorous bound on the float error; triangles whose float normal is too
//     inaccurate are checked against every plane. The float part only narrows candidates.
#include "engine/geometry/convex_hull.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>

#include "engine/geometry/predicates.h"
#include "engine/util/check.h"
#include "engine/util/parallel.h"

namespace xmpvo {
namespace {

constexpr uint32_t kNone = ~uint32_t(0);

inline uint64_t Mix(uint64_t x) {  // splitmix64 finaliser
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ull;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebull;
  x ^= x >> 31;
  return x;
}

// ---------------------------------------------------------------------------------------
// Step 1: quickhull with exact predicates.

class QuickHull {
 public:
  struct Face {
    uint32_t v[3];
    uint32_t nb[3];  // neighbour across edge (v[i], v[i+1])
    uint32_t head;   // first outside point, linked through next_
    uint32_t far;    // the outside point farthest from the plane (float estimate)
    double far_dist;
    double n[3];  // float unit normal, only to rank faces and outside points
    uint32_t stamp;
    bool visible;
    bool alive;
  };

  // xyz: 3 doubles per point. Returns false when all points are coplanar.
  bool Build(const std::vector<double>& xyz);

  const std::vector<Face>& faces() const { return faces_; }
  const uint32_t* simplex() const { return simplex_; }

 private:
  const double* P(uint32_t i) const { return &(*xyz_)[3 * size_t(i)]; }
  int Side(const Face& f, uint32_t p) const {
    return Orient3d(P(f.v[0]), P(f.v[1]), P(f.v[2]), P(p));
  }
  bool FindSimplex();
  uint32_t NewFace(uint32_t a, uint32_t b, uint32_t c);
  double Distance(const Face& f, uint32_t p) const {  // float estimate
    const double *q = P(p), *a = P(f.v[0]);
    return f.n[0] * (q[0] - a[0]) + f.n[1] * (q[1] - a[1]) + f.n[2] * (q[2] - a[2]);
  }
  void AddOutside(uint32_t f, uint32_t p, double distance);
  void Assign(uint32_t q, uint32_t first, uint32_t last);
  void AddPoint(uint32_t f0);

  const std::vector<double>* xyz_ = nullptr;
  uint32_t num_points_ = 0;
  uint32_t simplex_[4] = {0, 0, 0, 0};
  std::vector<Face> faces_;
  std::vector<uint32_t> free_faces_;
  std::vector<uint32_t> next_;
  std::vector<uint32_t> pending_;  // faces that may have outside points
  uint32_t stamp_ = 0;
  // Scratch for AddPoint.
  std::vector<uint32_t> visible_, horizon_face_, horizon_edge_, horizon_begin_, new_faces_;
  std::vector<uint32_t> start_face_, start_stamp_;
};

uint32_t QuickHull::NewFace(uint32_t a, uint32_t b, uint32_t c) {
  uint32_t id;
  if (!free_faces_.empty()) {
    id = free_faces_.back();
    free_faces_.pop_back();
  } else {
    id = uint32_t(faces_.size());
    faces_.emplace_back();
  }
  Face& f = faces_[id];
  f.v[0] = a;
  f.v[1] = b;
  f.v[2] = c;
  f.nb[0] = f.nb[1] = f.nb[2] = kNone;
  f.head = kNone;
  f.far = kNone;
  f.far_dist = -1;
  f.stamp = 0;
  f.visible = false;
  f.alive = true;
  const double *pa = P(a), *pb = P(b), *pc = P(c);
  const double ux = pb[0] - pa[0], uy = pb[1] - pa[1], uz = pb[2] - pa[2];
  const double vx = pc[0] - pa[0], vy = pc[1] - pa[1], vz = pc[2] - pa[2];
  const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
  const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
  const double scale = len > 0 ? 1 / len : 0;
  f.n[0] = nx * scale;
  f.n[1] = ny * scale;
  f.n[2] = nz * scale;
  return id;
}

// Puts q in the list of the first new face it is strictly outside of, if any, trying
// new_faces_[first, last) before the others.
void QuickHull::Assign(uint32_t q, uint32_t first, uint32_t last) {
  const uint32_t n = uint32_t(new_faces_.size());
  for (uint32_t k = first; k < last; ++k) {
    const uint32_t f = new_faces_[k];
    if (Side(faces_[f], q) > 0) return AddOutside(f, q, Distance(faces_[f], q));
  }
  for (uint32_t k = 0; k < n; ++k) {
    if (k == first) k = last;
    if (k >= n) break;
    const uint32_t f = new_faces_[k];
    if (Side(faces_[f], q) > 0) return AddOutside(f, q, Distance(faces_[f], q));
  }
}

void QuickHull::AddOutside(uint32_t fi, uint32_t p, double d) {
  Face& f = faces_[fi];
  next_[p] = f.head;
  f.head = p;
  if (f.far == kNone || d > f.far_dist) {
    f.far = p;
    f.far_dist = d;
  }
}

bool QuickHull::FindSimplex() {
  const uint32_t n = num_points_;
  // First point: lexicographic minimum. Second: farthest from it (float), else any
  // different point.
  uint32_t i0 = 0;
  for (uint32_t i = 1; i < n; ++i) {
    if (std::lexicographical_compare(P(i), P(i) + 3, P(i0), P(i0) + 3)) i0 = i;
  }
  auto same = [&](uint32_t i, uint32_t j) {
    return P(i)[0] == P(j)[0] && P(i)[1] == P(j)[1] && P(i)[2] == P(j)[2];
  };
  uint32_t i1 = kNone;
  double best = -1;
  for (uint32_t i = 0; i < n; ++i) {
    const double dx = P(i)[0] - P(i0)[0], dy = P(i)[1] - P(i0)[1], dz = P(i)[2] - P(i0)[2];
    const double d = dx * dx + dy * dy + dz * dz;
    if (d > best && !same(i, i0)) {
      best = d;
      i1 = i;
    }
  }
  if (i1 == kNone) return false;
  // Third: farthest from the line (float), verified exactly: three points are collinear
  // iff all three coordinate projections are.
  auto collinear = [&](uint32_t a, uint32_t b, uint32_t c) {
    const double *pa = P(a), *pb = P(b), *pc = P(c);
    for (int k = 0; k < 3; ++k) {
      const double qa[2] = {pa[k], pa[(k + 1) % 3]}, qb[2] = {pb[k], pb[(k + 1) % 3]},
                   qc[2] = {pc[k], pc[(k + 1) % 3]};
      if (Orient2d(qa, qb, qc) != 0) return false;
    }
    return true;
  };
  const double *a = P(i0), *b = P(i1);
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  uint32_t i2 = kNone;
  best = -1;
  for (uint32_t i = 0; i < n; ++i) {
    const double vx = P(i)[0] - a[0], vy = P(i)[1] - a[1], vz = P(i)[2] - a[2];
    const double cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
    const double d = cx * cx + cy * cy + cz * cz;
    if (d > best) {
      best = d;
      i2 = i;
    }
  }
  if (collinear(i0, i1, i2)) {
    i2 = kNone;
    for (uint32_t i = 0; i < n && i2 == kNone; ++i) {
      if (!collinear(i0, i1, i)) i2 = i;
    }
    if (i2 == kNone) return false;
  }
  // Fourth: farthest from the plane (float), verified exactly.
  const double* c = P(i2);
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
  uint32_t i3 = kNone;
  best = -1;
  for (uint32_t i = 0; i < n; ++i) {
    const double d =
        std::abs(nx * (P(i)[0] - a[0]) + ny * (P(i)[1] - a[1]) + nz * (P(i)[2] - a[2]));
    if (d > best) {
      best = d;
      i3 = i;
    }
  }
  int s = Orient3d(P(i0), P(i1), P(i2), P(i3));
  if (s == 0) {
    i3 = kNone;
    for (uint32_t i = 0; i < n && i3 == kNone; ++i) {
      s = Orient3d(P(i0), P(i1), P(i2), P(i));
      if (s != 0) i3 = i;
    }
    if (i3 == kNone) return false;
  }
  if (s > 0) std::swap(i1, i2);  // now Orient3d(i0, i1, i2, i3) < 0
  simplex_[0] = i0;
  simplex_[1] = i1;
  simplex_[2] = i2;
  simplex_[3] = i3;
  return true;
}

bool QuickHull::Build(const std::vector<double>& xyz) {
  xyz_ = &xyz;
  num_points_ = uint32_t(xyz.size() / 3);
  faces_.clear();
  free_faces_.clear();
  pending_.clear();
  if (num_points_ < 4 || !FindSimplex()) return false;
  faces_.reserve(2 * size_t(num_points_) + 16);  // a hull has at most 2n - 4 faces
  next_.assign(num_points_, kNone);
  start_face_.assign(num_points_, kNone);
  start_stamp_.assign(num_points_, 0);

  // With Orient3d(s0, s1, s2, s3) < 0 these four faces face outward (each is an even
  // permutation of (s0 s1 s2 s3) with its opposite vertex last).
  const uint32_t* s = simplex_;
  const uint32_t tri[4][3] = {
      {s[0], s[1], s[2]}, {s[0], s[3], s[1]}, {s[1], s[3], s[2]}, {s[2], s[3], s[0]}};
  for (const auto& t : tri) NewFace(t[0], t[1], t[2]);
  for (uint32_t f = 0; f < 4; ++f) {
    for (int i = 0; i < 3; ++i) {
      const uint32_t u = faces_[f].v[i], v = faces_[f].v[(i + 1) % 3];
      for (uint32_t g = 0; g < 4; ++g) {
        for (int j = 0; j < 3; ++j) {
          if (faces_[g].v[j] == v && faces_[g].v[(j + 1) % 3] == u) faces_[f].nb[i] = g;
        }
      }
      XMPVO_CHECK(faces_[f].nb[i] != kNone);
    }
  }
  for (uint32_t p = 0; p < num_points_; ++p) {
    if (p == s[0] || p == s[1] || p == s[2] || p == s[3]) continue;
    for (uint32_t f = 0; f < 4; ++f) {
      if (Side(faces_[f], p) > 0) {
        AddOutside(f, p, Distance(faces_[f], p));
        break;
      }
    }
  }
  for (uint32_t f = 0; f < 4; ++f) {
    if (faces_[f].head != kNone) pending_.push_back(f);
  }
  while (!pending_.empty()) {
    const uint32_t f = pending_.back();
    pending_.pop_back();
    if (faces_[f].alive && faces_[f].head != kNone) AddPoint(f);
  }
  return true;
}

// Adds the farthest outside point of face f0: removes every face that sees it strictly
// (a connected set whose boundary is a simple cycle, the horizon), cones the horizon to
// the point, and hands the removed faces' outside points to the new faces. A point above
// a removed face that is outside the new hull is above one of the new faces.
void QuickHull::AddPoint(uint32_t f0) {
  const uint32_t p = faces_[f0].far;
  ++stamp_;
  visible_.clear();
  horizon_face_.clear();
  horizon_edge_.clear();
  faces_[f0].stamp = stamp_;
  faces_[f0].visible = true;
  visible_.push_back(f0);
  horizon_begin_.clear();
  for (size_t k = 0; k < visible_.size(); ++k) {
    const uint32_t f = visible_[k];
    horizon_begin_.push_back(uint32_t(horizon_face_.size()));  // f's edges are contiguous
    for (int i = 0; i < 3; ++i) {
      const uint32_t g = faces_[f].nb[i];
      Face& fg = faces_[g];
      if (fg.stamp != stamp_) {
        fg.stamp = stamp_;
        fg.visible = Side(fg, p) > 0;
        if (fg.visible) visible_.push_back(g);
      }
      if (!fg.visible) {
        horizon_face_.push_back(f);
        horizon_edge_.push_back(uint32_t(i));
      }
    }
  }
  horizon_begin_.push_back(uint32_t(horizon_face_.size()));
  // One new face per horizon edge (u, v): (u, v, p).
  new_faces_.clear();
  for (size_t k = 0; k < horizon_face_.size(); ++k) {
    const uint32_t f = horizon_face_[k];
    const int i = int(horizon_edge_[k]);
    const uint32_t u = faces_[f].v[i], v = faces_[f].v[(i + 1) % 3], g = faces_[f].nb[i];
    const uint32_t nf = NewFace(u, v, p);  // may reallocate faces_: no references held
    faces_[nf].nb[0] = g;
    Face& fg = faces_[g];
    for (int j = 0; j < 3; ++j) {
      if (fg.v[j] == v && fg.v[(j + 1) % 3] == u) fg.nb[j] = nf;
    }
    XMPVO_CHECK(start_stamp_[u] != stamp_);  // the horizon is a simple cycle
    start_stamp_[u] = stamp_;
    start_face_[u] = nf;
    new_faces_.push_back(nf);
  }
  for (uint32_t nf : new_faces_) {
    const uint32_t v = faces_[nf].v[1];
    XMPVO_CHECK(start_stamp_[v] == stamp_);
    const uint32_t m = start_face_[v];  // (v, w, p): shares edge (v, p)
    faces_[nf].nb[1] = m;
    faces_[m].nb[2] = nf;
  }
  // Hand the outside points of each visible face to the new faces, trying first the ones
  // built on that face's own horizon edges (new_faces_[k] is built on horizon edge k).
  for (size_t k = 0; k < visible_.size(); ++k) {
    const uint32_t f = visible_[k];
    const uint32_t hb = horizon_begin_[k], he = horizon_begin_[k + 1];
    for (uint32_t q = faces_[f].head, next; q != kNone; q = next) {
      next = next_[q];
      if (q != p) Assign(q, hb, he);
    }
    faces_[f].alive = false;
    faces_[f].head = kNone;
    free_faces_.push_back(f);
  }
  for (uint32_t nf : new_faces_) {
    if (faces_[nf].head != kNone) pending_.push_back(nf);
  }
}

// ---------------------------------------------------------------------------------------
// Step 2 helpers.

constexpr double kU = 1.1102230246251565e-16;  // 2^-53
constexpr double kCell = 1.0 / 256;            // direction cell size
constexpr double kMaxNormalError = kCell / 4;  // beyond this, no hashing

// Unit normal of (a, b, c) and a bound on the absolute error of each of its components
// relative to the exact unit normal of the triangle with these double vertices. The
// differences are correctly rounded (relative error u), so each cross product component
// has error <= ~6u (|p1| + |p2|); the unit vector then errs by <= 2 |error| / |normal|
// plus a few u for the normalisation. 16u and 32u cover that with margin.
// Returns an infinite error when the bound is meaningless (degenerate, overflow, underflow).
double UnitNormal(const double* a, const double* b, const double* c, double* n) {
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double p[6] = {uy * vz, uz * vy, uz * vx, ux * vz, ux * vy, uy * vx};
  const double cx = p[0] - p[1], cy = p[2] - p[3], cz = p[4] - p[5];
  const double ex = std::abs(p[0]) + std::abs(p[1]), ey = std::abs(p[2]) + std::abs(p[3]),
               ez = std::abs(p[4]) + std::abs(p[5]);
  const double len = std::sqrt(cx * cx + cy * cy + cz * cz);
  const double elen = std::sqrt(ex * ex + ey * ey + ez * ez);
  if (!(len > 1e-280) || !std::isfinite(len) || !std::isfinite(elen)) {
    n[0] = n[1] = n[2] = 0;
    return INFINITY;
  }
  n[0] = cx / len;
  n[1] = cy / len;
  n[2] = cz / len;
  return 16 * kU * (elen / len) + 32 * kU;
}

// The best-conditioned of the three rotations (same orientation) of a triangle.
double BestUnitNormal(const double* a, const double* b, const double* c, double* n) {
  double err = UnitNormal(a, b, c, n);
  if (err <= 1e-9) return err;
  double m[3];
  const double e1 = UnitNormal(b, c, a, m);
  if (e1 < err) {
    err = e1;
    std::copy(m, m + 3, n);
  }
  const double e2 = UnitNormal(c, a, b, m);
  if (e2 < err) {
    err = e2;
    std::copy(m, m + 3, n);
  }
  return err;
}

inline int CellIndex(double x) { return int(std::floor(x / kCell)); }
inline uint32_t CellKey(int ix, int iy, int iz) {
  return uint32_t(ix + 512) << 20 | uint32_t(iy + 512) << 10 | uint32_t(iz + 512);
}

// Open-addressing map from a key to a range [begin, end) of a value array.
class RangeTable {
 public:
  void Build(std::vector<std::pair<uint64_t, uint32_t>>& pairs, std::vector<uint32_t>& values) {
    std::sort(pairs.begin(), pairs.end());
    values.resize(pairs.size());
    size_t size = 16;
    while (size < 2 * pairs.size()) size *= 2;
    mask_ = size - 1;
    slots_.assign(size, Slot{});
    for (size_t i = 0; i < pairs.size();) {
      size_t j = i;
      while (j < pairs.size() && pairs[j].first == pairs[i].first) {
        values[j] = pairs[j].second;
        ++j;
      }
      size_t h = Mix(pairs[i].first) & mask_;
      while (slots_[h].used) h = (h + 1) & mask_;
      slots_[h] = Slot{pairs[i].first, uint32_t(i), uint32_t(j), true};
      i = j;
    }
  }
  // Returns false when the key is absent.
  bool Find(uint64_t key, uint32_t& begin, uint32_t& end) const {
    if (slots_.empty()) return false;
    for (size_t h = Mix(key) & mask_;; h = (h + 1) & mask_) {
      const Slot& s = slots_[h];
      if (!s.used) return false;
      if (s.key == key) {
        begin = s.begin;
        end = s.end;
        return true;
      }
    }
  }

 private:
  struct Slot {
    uint64_t key = 0;
    uint32_t begin = 0, end = 0;
    bool used = false;
  };
  std::vector<Slot> slots_;
  size_t mask_ = 0;
};

// Renumbers the points along a Morton curve (and the triangles with them), so that points
// near each other in space are near each other in memory: the hull's conflict lists and
// the per-triangle work then stay in cache.
void SpatialReorder(std::vector<double>& xyz, std::vector<uint32_t>& tri) {
  const size_t n = xyz.size() / 3;
  if (n < 1024) return;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], xyz[3 * i + k]);
      hi[k] = std::max(hi[k], xyz[3 * i + k]);
    }
  }
  auto spread = [](uint64_t x) {  // 21 bits -> every third bit
    x &= 0x1fffff;
    x = (x | x << 32) & 0x1f00000000ffffull;
    x = (x | x << 16) & 0x1f0000ff0000ffull;
    x = (x | x << 8) & 0x100f00f00f00f00full;
    x = (x | x << 4) & 0x10c30c30c30c30c3ull;
    x = (x | x << 2) & 0x1249249249249249ull;
    return x;
  };
  std::vector<std::pair<uint64_t, uint32_t>> keys(n);
  for (size_t i = 0; i < n; ++i) {
    uint64_t key = 0;
    for (int k = 0; k < 3; ++k) {
      const double extent = hi[k] - lo[k];
      const double t = extent > 0 ? (xyz[3 * i + k] - lo[k]) / extent : 0;
      key |= spread(uint64_t(std::clamp(t, 0.0, 1.0) * 2097151.0)) << k;
    }
    keys[i] = {key, uint32_t(i)};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<double> sorted(xyz.size());
  std::vector<uint32_t> new_id(n);
  for (size_t i = 0; i < n; ++i) {
    const uint32_t old = keys[i].second;
    new_id[old] = uint32_t(i);
    std::copy(&xyz[3 * size_t(old)], &xyz[3 * size_t(old)] + 3, &sorted[3 * i]);
  }
  xyz.swap(sorted);
  for (uint32_t& v : tri) v = new_id[v];
}

// Same vertices in the same cyclic order?
inline bool SameOrientation(const uint32_t* t, uint32_t a, uint32_t b, uint32_t c) {
  return (t[0] == a && t[1] == b && t[2] == c) || (t[0] == b && t[1] == c && t[2] == a) ||
         (t[0] == c && t[1] == a && t[2] == b);
}

uint32_t Find(std::vector<uint32_t>& parent, uint32_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// The triangles over the points they reference: the hull is over these only.
struct HullInput {
  std::vector<double> xyz;    // 3 per point
  std::vector<uint32_t> tri;  // 3 point indices per triangle
  uint32_t num_points = 0;
  const double* P(uint32_t i) const { return &xyz[3 * size_t(i)]; }
};

// Compacts the referenced vertices and renumbers them along a Morton curve.
HullInput CompactVertices(const double* positions, const uint32_t* triangles,
                          size_t num_triangles) {
  HullInput in;
  uint32_t max_index = 0;
  for (size_t i = 0; i < 3 * num_triangles; ++i) max_index = std::max(max_index, triangles[i]);
  std::vector<uint32_t> local(size_t(max_index) + 1, kNone);
  in.tri.resize(3 * num_triangles);
  for (size_t i = 0; i < 3 * num_triangles; ++i) {
    const uint32_t v = triangles[i];
    if (local[v] == kNone) {
      local[v] = in.num_points++;
      in.xyz.insert(in.xyz.end(), positions + 3 * size_t(v), positions + 3 * size_t(v) + 3);
    }
    in.tri[i] = local[v];
  }
  local = {};
  SpatialReorder(in.xyz, in.tri);
  return in;
}

struct Plane {
  uint32_t v[3];     // representative hull triangle, outward
  uint32_t witness;  // a point strictly inside the plane's half-space
  double n[3], err;  // float unit normal and its error bound
};

struct HullPlanes {
  std::vector<Plane> planes;
  std::vector<uint32_t> plane_of;  // per hull face slot (alive ones)
};

// Groups hull faces into planes: neighbours whose opposite vertex is on the plane. The
// best-conditioned triangle represents the plane; its witness is a simplex vertex strictly
// inside.
HullPlanes GroupIntoPlanes(const QuickHull& hull, const HullInput& in) {
  const auto& faces = hull.faces();
  const uint32_t num_slots = uint32_t(faces.size());
  auto P = [&](uint32_t i) { return in.P(i); };
  std::vector<uint32_t> parent(num_slots);
  std::iota(parent.begin(), parent.end(), 0u);
  for (uint32_t f = 0; f < num_slots; ++f) {
    if (!faces[f].alive) continue;
    const uint32_t* fv = faces[f].v;
    for (int i = 0; i < 3; ++i) {
      const uint32_t g = faces[f].nb[i];
      if (g < f) continue;
      const uint32_t* gv = faces[g].v;
      const uint32_t u = fv[i], w = fv[(i + 1) % 3];
      const uint32_t opposite =
          gv[0] != u && gv[0] != w ? gv[0] : (gv[1] != u && gv[1] != w ? gv[1] : gv[2]);
      if (Orient3d(P(fv[0]), P(fv[1]), P(fv[2]), P(opposite)) == 0) {
        parent[Find(parent, f)] = Find(parent, g);
      }
    }
  }
  HullPlanes hp;
  std::vector<Plane>& planes = hp.planes;
  planes.reserve(num_slots);
  hp.plane_of.assign(num_slots, kNone);  // by root, then by face
  for (uint32_t f = 0; f < num_slots; ++f) {
    if (!faces[f].alive) continue;
    const uint32_t root = Find(parent, f);
    const uint32_t* v = faces[f].v;
    double n[3];
    const double err = BestUnitNormal(P(v[0]), P(v[1]), P(v[2]), n);
    if (hp.plane_of[root] == kNone) {
      hp.plane_of[root] = uint32_t(planes.size());
      planes.push_back(Plane{{v[0], v[1], v[2]}, kNone, {n[0], n[1], n[2]}, err});
    }
    Plane& pl = planes[hp.plane_of[root]];
    if (err < pl.err) {  // the best-conditioned triangle represents the plane
      std::copy(v, v + 3, pl.v);
      std::copy(n, n + 3, pl.n);
      pl.err = err;
    }
  }
  for (uint32_t f = 0; f < num_slots; ++f) {
    if (faces[f].alive) hp.plane_of[f] = hp.plane_of[Find(parent, f)];
  }
  for (Plane& pl : planes) {
    for (int k = 0; k < 4 && pl.witness == kNone; ++k) {
      const uint32_t s = hull.simplex()[k];
      if (Orient3d(P(pl.v[0]), P(pl.v[1]), P(pl.v[2]), P(s)) < 0) pl.witness = s;
    }
    XMPVO_CHECK(pl.witness != kNone);
  }
  return hp;
}

// Hull faces around each hull vertex (CSR).
struct VertexFaces {
  std::vector<uint32_t> begin, faces;
  uint32_t degree(uint32_t v) const { return begin[v + 1] - begin[v]; }
  const uint32_t* around(uint32_t v) const { return &faces[begin[v]]; }
};

VertexFaces FacesAroundVertices(const QuickHull& hull, uint32_t num_points) {
  const auto& faces = hull.faces();
  const uint32_t num_slots = uint32_t(faces.size());
  VertexFaces vf;
  vf.begin.assign(size_t(num_points) + 1, 0);
  for (uint32_t f = 0; f < num_slots; ++f) {
    if (!faces[f].alive) continue;
    for (uint32_t v : faces[f].v) ++vf.begin[v + 1];
  }
  for (uint32_t v = 0; v < num_points; ++v) vf.begin[v + 1] += vf.begin[v];
  vf.faces.resize(vf.begin[num_points]);
  std::vector<uint32_t> fill(vf.begin.begin(), vf.begin.end() - 1);
  for (uint32_t f = 0; f < num_slots; ++f) {
    if (!faces[f].alive) continue;
    for (uint32_t v : faces[f].v) vf.faces[fill[v]++] = f;
  }
  return vf;
}

// The exact test of a triangle against one hull plane; safe to call from several threads.
class PlaneTest {
 public:
  PlaneTest(const HullInput& in, const std::vector<Plane>& planes)
      : in_(in), planes_(planes), on_plane_(in.num_points) {
    for (auto& x : on_plane_) x.store(0, std::memory_order_relaxed);
  }
  // 1 when (a, b, c) lies on the plane and faces outward, 0 when it lies on it facing
  // inward (or is degenerate), -1 when it is not on the plane. `known` is on the plane.
  int operator()(uint32_t a, uint32_t b, uint32_t c, uint32_t plane, uint32_t known) {
    for (uint32_t v : {a, b, c}) {
      if (v != known && !VertexOn(v, plane)) return -1;
    }
    return Orient3d(in_.P(a), in_.P(b), in_.P(c), in_.P(planes_[plane].witness)) < 0 ? 1 : 0;
  }

 private:
  bool VertexOn(uint32_t v, uint32_t plane) {
    if (on_plane_[v].load(std::memory_order_relaxed) == plane + 1) return true;
    const Plane& pl = planes_[plane];
    if (Orient3d(in_.P(pl.v[0]), in_.P(pl.v[1]), in_.P(pl.v[2]), in_.P(v)) != 0) return false;
    on_plane_[v].store(plane + 1, std::memory_order_relaxed);
    return true;
  }

  const HullInput& in_;
  const std::vector<Plane>& planes_;
  // Last plane each vertex was found on (+1), so shared vertices are tested once.
  std::vector<std::atomic<uint32_t>> on_plane_;
};

constexpr uint8_t kDeferred = 2;

// Pass 1, triangle t with a hull vertex h: a triangle on a hull plane through h lies on
// the plane of some hull face around h (the hull surface is an embedded triangulation, so
// h is a vertex of the faces covering it in that plane). Others are kDeferred (pass 2).
uint8_t ClassifyAtHullVertex(const HullInput& in, const QuickHull& hull, const HullPlanes& hp,
                             const VertexFaces& vf, PlaneTest& test_plane, size_t t) {
  const uint32_t* tv = &in.tri[3 * t];
  const uint32_t a = tv[0], b = tv[1], c = tv[2];
  if (a == b || b == c || a == c) return 0;
  uint32_t h = kNone, degree = kNone;
  for (uint32_t v : {a, b, c}) {
    const uint32_t d = vf.degree(v);
    if (d > 0 && d < degree) {
      h = v;
      degree = d;
    }
  }
  if (h == kNone) return kDeferred;
  const uint32_t* around = vf.around(h);
  for (uint32_t k = 0; k < degree; ++k) {
    const uint32_t* fv = hull.faces()[around[k]].v;
    auto has = [&](uint32_t x) { return fv[0] == x || fv[1] == x || fv[2] == x; };
    if (has(a) && has(b) && has(c)) return SameOrientation(fv, a, b, c) ? 1 : 0;
  }
  uint32_t tried[8];
  int num_tried = 0;
  for (uint32_t k = 0; k < degree; ++k) {
    const uint32_t plane = hp.plane_of[around[k]];
    if (std::find(tried, tried + num_tried, plane) != tried + num_tried) continue;
    if (num_tried < 8) tried[num_tried++] = plane;
    const int r = test_plane(a, b, c, plane, h);
    if (r >= 0) return uint8_t(r);
  }
  return 0;
}

// Pass 2, triangles without a hull vertex (tiles inside hull faces): the planes hashed by
// their float normal into direction cells; planes with inaccurate float normals are
// checked for every such triangle.
class DirectionCells {
 public:
  explicit DirectionCells(const std::vector<Plane>& planes) : num_planes_(planes.size()) {
    std::vector<std::pair<uint64_t, uint32_t>> cell_pairs;
    for (uint32_t i = 0; i < planes.size(); ++i) {
      const Plane& pl = planes[i];
      if (!(pl.err <= kMaxNormalError)) {
        always_.push_back(i);
        continue;
      }
      max_plane_err_ = std::max(max_plane_err_, pl.err);
      cell_pairs.emplace_back(CellKey(CellIndex(pl.n[0]), CellIndex(pl.n[1]), CellIndex(pl.n[2])),
                              i);
    }
    cells_.Build(cell_pairs, cell_planes_);
  }

  uint8_t Classify(const HullInput& in, PlaneTest& test_plane, size_t t) const {
    const uint32_t a = in.tri[3 * t], b = in.tri[3 * t + 1], c = in.tri[3 * t + 2];
    for (uint32_t plane : always_) {
      const int r = test_plane(a, b, c, plane, kNone);
      if (r >= 0) return uint8_t(r);
    }
    double n[3];
    const double err = BestUnitNormal(in.P(a), in.P(b), in.P(c), n);
    if (!(err <= kMaxNormalError)) {
      for (uint32_t plane = 0; plane < num_planes_; ++plane) {
        const int r = test_plane(a, b, c, plane, kNone);
        if (r >= 0) return uint8_t(r);
      }
      return 0;
    }
    // Every plane whose exact normal equals this triangle's is within err + max_plane_err
    // of n in each component, so it lies in one of these cells.
    const double tol = err + max_plane_err_;
    int lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
      lo[k] = CellIndex(n[k] - tol);
      hi[k] = CellIndex(n[k] + tol);
    }
    uint32_t begin, end;
    for (int ix = lo[0]; ix <= hi[0]; ++ix) {
      for (int iy = lo[1]; iy <= hi[1]; ++iy) {
        for (int iz = lo[2]; iz <= hi[2]; ++iz) {
          if (!cells_.Find(CellKey(ix, iy, iz), begin, end)) continue;
          for (uint32_t k = begin; k < end; ++k) {
            const int r = test_plane(a, b, c, cell_planes_[k], kNone);
            if (r >= 0) return uint8_t(r);
          }
        }
      }
    }
    return 0;
  }

 private:
  size_t num_planes_;
  std::vector<uint32_t> always_;
  double max_plane_err_ = 0;
  RangeTable cells_;
  std::vector<uint32_t> cell_planes_;
};

}  // namespace

std::vector<uint8_t> TrianglesOnConvexHull(const double* positions, const uint32_t* triangles,
                                           size_t num_triangles) {
  std::vector<uint8_t> result(num_triangles, 0);
  if (num_triangles == 0) return result;
  const HullInput in = CompactVertices(positions, triangles, num_triangles);

  // Step 1.
  QuickHull hull;
  if (!hull.Build(in.xyz)) return result;  // all coplanar: no 3D hull

  // Step 2.
  const HullPlanes hp = GroupIntoPlanes(hull, in);
  const VertexFaces vf = FacesAroundVertices(hull, in.num_points);
  PlaneTest test_plane(in, hp.planes);
  std::atomic<bool> any_deferred{false};
  ParallelForChunks<size_t>(0, num_triangles, 2048, [&](size_t lo, size_t hi) {
    bool deferred = false;
    for (size_t t = lo; t < hi; ++t) {
      result[t] = ClassifyAtHullVertex(in, hull, hp, vf, test_plane, t);
      deferred = deferred || result[t] == kDeferred;
    }
    if (deferred) any_deferred.store(true, std::memory_order_relaxed);
  });
  if (!any_deferred.load()) return result;

  const DirectionCells cells(hp.planes);
  ParallelForChunks<size_t>(0, num_triangles, 2048, [&](size_t lo, size_t hi) {
    for (size_t t = lo; t < hi; ++t) {
      if (result[t] == kDeferred) result[t] = cells.Classify(in, test_plane, t);
    }
  });
  return result;
}

}  // namespace xmpvo
