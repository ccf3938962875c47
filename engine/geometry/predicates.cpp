// SPDX-License-Identifier: Apache-2.0
// Orient2d / Orient3d: a semi-static floating-point filter (Shewchuk's error bounds for the
// determinant of rounded coordinate differences) and, when it cannot decide, an exact
// evaluation with floating-point expansions (Shewchuk, "Adaptive Precision Floating-Point
// Arithmetic and Fast Robust Geometric Predicates", 1997). Orient3d follows his adaptive
// stages B (the exact determinant of the rounded differences) and C (plus first-order
// tail terms) before a full exact evaluation, which forms the coordinate differences
// exactly as two-term expansions and multiplies them out with zero elimination.
//
// Requires IEEE double arithmetic with round-to-nearest and no value-changing
// optimisation (no -ffast-math, no FMA contraction in the filter).
#include "engine/geometry/predicates.h"

#ifdef __FAST_MATH__
#error "predicates.cpp must not be compiled with -ffast-math: its error bounds assume IEEE rounding"
#endif

#include <algorithm>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <mutex>
#include <vector>

#include "engine/util/work_counters.h"

#if defined(__clang__)
#pragma clang fp contract(off)
#endif

namespace xmpvo {
namespace {

// ---------------------------------------------------------------------------------------
// Call statistics: one block of counters per thread, written only by its thread (plain
// relaxed load + store, no read-modify-write), summed on request. Blocks of finished
// threads are folded into `retired`.

struct CounterBlock {
  std::atomic<uint64_t> o3_calls{0}, o3_exact{0}, o2_calls{0}, o2_exact{0};
};

struct CounterRegistry {
  std::mutex mutex;
  std::vector<CounterBlock*> live;
  PredicateStats retired;
};

CounterRegistry& Registry() {
  static CounterRegistry* registry = new CounterRegistry;  // Never destroyed: threads may
  return *registry;                                        // outlive static destruction.
}

inline uint64_t Load(const std::atomic<uint64_t>& c) { return c.load(std::memory_order_relaxed); }
inline void Bump(std::atomic<uint64_t>& c) {
  c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
}

struct ThreadCounters {
  CounterBlock block;
  ThreadCounters() {
    CounterRegistry& r = Registry();
    std::lock_guard<std::mutex> lock(r.mutex);
    r.live.push_back(&block);
  }
  ~ThreadCounters() {
    CounterRegistry& r = Registry();
    std::lock_guard<std::mutex> lock(r.mutex);
    r.retired.orient3d_calls += Load(block.o3_calls);
    r.retired.orient3d_exact += Load(block.o3_exact);
    r.retired.orient2d_calls += Load(block.o2_calls);
    r.retired.orient2d_exact += Load(block.o2_exact);
    for (size_t i = 0; i < r.live.size(); ++i) {
      if (r.live[i] == &block) {
        r.live[i] = r.live.back();
        r.live.pop_back();
        break;
      }
    }
  }
};

CounterBlock& Counters() {
  thread_local ThreadCounters counters;
  return counters.block;
}

// ---------------------------------------------------------------------------------------
// Expansion arithmetic. An expansion is an array of doubles, nonoverlapping, ordered by
// increasing magnitude, whose exact sum is the represented value; with zero elimination
// its last component carries the sign.

inline void TwoSum(double a, double b, double& x, double& y) {
  x = a + b;
  const double bv = x - a;
  const double av = x - bv;
  y = (a - av) + (b - bv);
}

inline void FastTwoSum(double a, double b, double& x, double& y) {  // needs |a| >= |b|
  x = a + b;
  y = b - (x - a);
}

inline void TwoDiff(double a, double b, double& x, double& y) {
  x = a - b;
  const double bv = a - x;
  const double av = x + bv;
  y = (a - av) + (bv - b);
}

// x + y == a * b exactly (barring overflow/underflow). With hardware FMA compiled in,
// std::fma is one instruction; otherwise it is a libm call, and Dekker's product with
// Veltkamp's split (exact for |a|,|b| < ~1e300) is faster.
#if defined(__FMA__) || defined(__aarch64__) || defined(__ARM_FEATURE_FMA)
inline void TwoProduct(double a, double b, double& x, double& y) {
  x = a * b;
  y = std::fma(a, b, -x);
}
#else
inline void Split(double a, double& hi, double& lo) {
  const double c = 134217729.0 * a;  // 2^27 + 1
  const double abig = c - a;
  hi = c - abig;
  lo = a - hi;
}
inline void TwoProduct(double a, double b, double& x, double& y) {
  x = a * b;
  double ahi, alo, bhi, blo;
  Split(a, ahi, alo);
  Split(b, bhi, blo);
  const double err1 = x - ahi * bhi;
  const double err2 = err1 - alo * bhi;
  const double err3 = err2 - ahi * blo;
  y = alo * blo - err3;
}
#endif

// h = e + f (zero-eliminated); h must hold ne + nf doubles. Returns the length of h.
int ExpansionSum(const double* e, int ne, const double* f, int nf, double* h) {
  if (ne == 0) {
    for (int i = 0; i < nf; ++i) h[i] = f[i];
    return nf;
  }
  if (nf == 0) {
    for (int i = 0; i < ne; ++i) h[i] = e[i];
    return ne;
  }
  // Merge by magnitude, then one running TwoSum chain (Shewchuk's FAST-EXPANSION-SUM).
  int i = 0, j = 0, n = 0;
  auto next = [&]() {
    if (j >= nf || (i < ne && std::abs(e[i]) < std::abs(f[j]))) return e[i++];
    return f[j++];
  };
  double q = next();
  double g = next();
  double hh;
  FastTwoSum(g, q, q, hh);
  if (hh != 0.0) h[n++] = hh;
  while (i < ne || j < nf) {
    g = next();
    TwoSum(q, g, q, hh);
    if (hh != 0.0) h[n++] = hh;
  }
  if (q != 0.0 || n == 0) h[n++] = q;
  return n;
}

// h = e * b (zero-eliminated); h must hold 2 * ne doubles. Returns the length of h.
int ScaleExpansion(const double* e, int ne, double b, double* h) {
  if (ne == 0 || b == 0.0) return 0;
  int n = 0;
  double q, hh;
  TwoProduct(e[0], b, q, hh);
  if (hh != 0.0) h[n++] = hh;
  for (int i = 1; i < ne; ++i) {
    double p1, p0, sum;
    TwoProduct(e[i], b, p1, p0);
    TwoSum(q, p0, sum, hh);
    if (hh != 0.0) h[n++] = hh;
    FastTwoSum(p1, sum, q, hh);
    if (hh != 0.0) h[n++] = hh;
  }
  if (q != 0.0) h[n++] = q;
  return n;
}

// h = e * f for short expansions (nf <= 2); h must hold 2 * ne * nf doubles.
int MultiplyExpansions(const double* e, int ne, const double* f, int nf, double* h) {
  if (nf == 0 || ne == 0) return 0;
  double t0[64], t1[64];
  const int n0 = ScaleExpansion(e, ne, f[0], t0);
  if (nf == 1) {
    for (int i = 0; i < n0; ++i) h[i] = t0[i];
    return n0;
  }
  const int n1 = ScaleExpansion(e, ne, f[1], t1);
  return ExpansionSum(t0, n0, t1, n1, h);
}

void Negate(double* e, int n) {
  for (int i = 0; i < n; ++i) e[i] = -e[i];
}

int SignOf(const double* e, int n) {
  if (n == 0) return 0;
  const double top = e[n - 1];
  return top > 0.0 ? 1 : (top < 0.0 ? -1 : 0);
}

// Exact a - b as a zero-eliminated expansion of length <= 2.
int Difference(double a, double b, double* out) {
  double x, y;
  TwoDiff(a, b, x, y);
  int n = 0;
  if (y != 0.0) out[n++] = y;
  if (x != 0.0) out[n++] = x;
  return n;
}

struct Expansion2 {
  double v[2];
  int n;
};

// Exact p*s - q*r for two-term inputs; out holds 16 doubles.
int CrossTerm(const Expansion2& p, const Expansion2& s, const Expansion2& q, const Expansion2& r,
              double* out) {
  double ps[8], qr[8];
  const int nps = MultiplyExpansions(p.v, p.n, s.v, s.n, ps);
  const int nqr = MultiplyExpansions(q.v, q.n, r.v, r.n, qr);
  Negate(qr, nqr);
  return ExpansionSum(ps, nps, qr, nqr, out);
}

// Exact sign of det[u, v, w] for rows given as two-term expansions.
int DeterminantSign(const Expansion2 (&u)[3], const Expansion2 (&v)[3], const Expansion2 (&w)[3]) {
  // det = ux (vy wz - vz wy) + uy (vz wx - vx wz) + uz (vx wy - vy wx)
  double minor[16], term_x[64], term_y[64], term_z[64], xy[128], det[192];
  int nx = 0, ny = 0, nz = 0;
  if (u[0].n > 0) {
    const int nm = CrossTerm(v[1], w[2], v[2], w[1], minor);
    nx = MultiplyExpansions(minor, nm, u[0].v, u[0].n, term_x);
  }
  if (u[1].n > 0) {
    const int nm = CrossTerm(v[2], w[0], v[0], w[2], minor);
    ny = MultiplyExpansions(minor, nm, u[1].v, u[1].n, term_y);
  }
  if (u[2].n > 0) {
    const int nm = CrossTerm(v[0], w[1], v[1], w[0], minor);
    nz = MultiplyExpansions(minor, nm, u[2].v, u[2].n, term_z);
  }
  const int nxy = ExpansionSum(term_x, nx, term_y, ny, xy);
  const int n = ExpansionSum(xy, nxy, term_z, nz, det);
  return SignOf(det, n);
}

int Orient3dExact(const double* a, const double* b, const double* c, const double* d) {
  Expansion2 u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k) {
    u[k].n = Difference(b[k], a[k], u[k].v);
    v[k].n = Difference(c[k], a[k], v[k].v);
    w[k].n = Difference(d[k], a[k], w[k].v);
  }
  return DeterminantSign(u, v, w);
}

int OrientDirectionExact(const double* a, const double* b, const double* c, const double* d) {
  Expansion2 u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k) {
    u[k].n = Difference(b[k], a[k], u[k].v);
    v[k].n = Difference(c[k], a[k], v[k].v);
    w[k].n = d[k] != 0.0 ? 1 : 0;
    w[k].v[0] = d[k];
  }
  return DeterminantSign(u, v, w);
}

int Orient2dExact(const double* a, const double* b, const double* c) {
  Expansion2 u[2], v[2];
  for (int k = 0; k < 2; ++k) {
    u[k].n = Difference(b[k], a[k], u[k].v);
    v[k].n = Difference(c[k], a[k], v[k].v);
  }
  double det[16];
  const int n = CrossTerm(u[0], v[1], u[1], v[0], det);
  return SignOf(det, n);
}

constexpr double kEps = DBL_EPSILON / 2;  // 2^-53, Shewchuk's epsilon
constexpr double kOrient3dBound = (7.0 + 56.0 * kEps) * kEps;
constexpr double kOrient3dBoundB = (3.0 + 28.0 * kEps) * kEps;
constexpr double kOrient3dBoundC = (26.0 + 288.0 * kEps) * kEps * kEps;
constexpr double kResultBound = (3.0 + 8.0 * kEps) * kEps;
constexpr double kOrient2dBound = (3.0 + 16.0 * kEps) * kEps;
// The relative bounds ignore underflow; determinants this small go to the exact path.
constexpr double kTiny = 1e-290;

// Shewchuk's second stage: the determinant of the rounded differences, exactly. It decides
// when it is far enough from zero (bound B), and is the exact answer when the differences
// were exact (grid coordinates, shared coordinate planes). Then stage C, then the full
// exact evaluation.
int Orient3dStageB(const double* a, const double* b, const double* c, const double* d,
                   double permanent) {
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
  double terms[3][8];
  int lengths[3];
  for (int k = 0; k < 3; ++k) {
    const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
    double p[2], q[2], minor[4];
    TwoProduct(v[k1], w[k2], p[1], p[0]);
    TwoProduct(v[k2], w[k1], q[1], q[0]);
    q[0] = -q[0];
    q[1] = -q[1];
    const int np = p[0] != 0.0 ? 2 : (p[1] != 0.0 ? 1 : 0);
    const int nq = q[0] != 0.0 ? 2 : (q[1] != 0.0 ? 1 : 0);
    const double* pp = p + 2 - np;  // skip a zero low part
    const double* qq = q + 2 - nq;
    const int nm = ExpansionSum(pp, np, qq, nq, minor);
    lengths[k] = ScaleExpansion(minor, nm, u[k], terms[k]);
  }
  double sum01[16], det[24];
  const int n01 = ExpansionSum(terms[0], lengths[0], terms[1], lengths[1], sum01);
  const int n = ExpansionSum(sum01, n01, terms[2], lengths[2], det);
  double estimate = 0;
  for (int i = 0; i < n; ++i) estimate += det[i];
  const double bound = kOrient3dBoundB * permanent + kTiny;
  if (estimate > bound) return 1;
  if (estimate < -bound) return -1;
  double ut[3], vt[3], wt[3], x;
  for (int k = 0; k < 3; ++k) {
    TwoDiff(b[k], a[k], x, ut[k]);
    TwoDiff(c[k], a[k], x, vt[k]);
    TwoDiff(d[k], a[k], x, wt[k]);
  }
  if (ut[0] == 0.0 && ut[1] == 0.0 && ut[2] == 0.0 && vt[0] == 0.0 && vt[1] == 0.0 &&
      vt[2] == 0.0 && wt[0] == 0.0 && wt[1] == 0.0 && wt[2] == 0.0) {
    return SignOf(det, n);  // the differences were exact, so is det
  }
  // Third stage: add the first-order tail terms in floating point (Shewchuk's bound C).
  const double bound_c = kOrient3dBoundC * permanent + kResultBound * std::abs(estimate) + kTiny;
  double corrected = estimate;
  for (int k = 0; k < 3; ++k) {
    const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
    corrected += u[k] * ((v[k1] * wt[k2] + w[k2] * vt[k1]) - (v[k2] * wt[k1] + w[k1] * vt[k2])) +
                 ut[k] * (v[k1] * w[k2] - v[k2] * w[k1]);
  }
  if (corrected > bound_c) return 1;
  if (corrected < -bound_c) return -1;
  return Orient3dExact(a, b, c, d);
}

// True when every coordinate is an integer of magnitude below 2^15. Then every value the
// filter computes is an integer below 2^53 (differences < 2^16, products of three < 2^49,
// the sum < 2^51), so its determinant is exact. Grid-aligned meshes such as the builtin
// scenes seen from integer eyes hit exact zeros often (a vertex in the plane of another
// facet), tens of thousands per view, each of which the expansion stages would otherwise
// take (figures: docs/design-notes.md).
inline bool SmallIntegers(const double* a, const double* b, const double* c, const double* d) {
  for (const double* p : {a, b, c, d})
    for (int k = 0; k < 3; ++k)
      if (!(std::abs(p[k]) < 32768.0) || p[k] != double(int32_t(p[k]))) return false;
  return true;
}

// Sign of det[b-a, c-a, d-a] when a, b, c are integers of magnitude below 2^15 (d any point
// of the exact domain): a grid mesh's face seen from an eye off the grid, e.g. the eye lying
// in a face's plane, where the filter fails and the expansion stages took every call. The
// normal n = (b-a) x (c-a) and n.a are then exact integers (differences < 2^16, products
// < 2^32, their differences < 2^33; n_k a_k < 2^48, the sum < 2^50), so
// det = n.d - n.a needs only the three products n_k d_k exactly: seven components.
int SmallIntegerPlaneSide(const double* a, const double* b, const double* c, const double* d) {
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                       u[0] * v[1] - u[1] * v[0]};
  const double na = n[0] * a[0] + n[1] * a[1] + n[2] * a[2];
  double sum[8], next[8];
  int len = 0;
  if (na != 0.0) sum[len++] = -na;
  for (int k = 0; k < 3; ++k) {
    double p[2], t[2];
    TwoProduct(n[k], d[k], p[1], p[0]);
    int np = 0;
    if (p[0] != 0.0) t[np++] = p[0];
    if (p[1] != 0.0) t[np++] = p[1];
    len = ExpansionSum(sum, len, t, np, next);
    for (int i = 0; i < len; ++i) sum[i] = next[i];
  }
  return SignOf(sum, len);
}

inline bool SmallIntegerPoint(const double* p) {
  for (int k = 0; k < 3; ++k)
    if (!(std::abs(p[k]) < 32768.0) || p[k] != double(int32_t(p[k]))) return false;
  return true;
}

// The work (a sort) this thread runs for, if any, counts its own fallbacks.
inline void CountExactFallback() {
  if (WorkCounters* w = CurrentWorkCounters())
    w->exact_fallbacks.fetch_add(1, std::memory_order_relaxed);
}

// Shewchuk's static bound for the 3x3 determinant of rounded coordinate differences
// (Orient3d's first stage); FilterFaceSides uses it for the same products in the same order.
constexpr double kFaceSideBound = kOrient3dBound;

// Every lane rounds exactly the operations of Orient3d's filter (transposed, the cross
// products shared between faces), so the bound holds with the matching permanent. Neither
// clone has FMA (and -ffp-contract=off keeps the compiler from fusing), so AVX2 lanes
// round like scalar code.
// With kSlack, also slack[k][l] = |det_k| less twice the bound: at most |exact det_k|.
template <bool kSlack>
__attribute__((always_inline)) inline void FaceSidesBody(FaceSideBatch& b,
                                                       double (*slack)[kFaceSideLanes]) {
  constexpr int kLanes = kFaceSideLanes;
  for (int l = 0; l < kLanes; ++l) {
    const double x0 = b.q[0][0][l], y0 = b.q[0][1][l], z0 = b.q[0][2][l];
    const double x1 = b.q[1][0][l], y1 = b.q[1][1][l], z1 = b.q[1][2][l];
    const double x2 = b.q[2][0][l], y2 = b.q[2][1][l], z2 = b.q[2][2][l];
    const double x3 = b.q[3][0][l], y3 = b.q[3][1][l], z3 = b.q[3][2][l];
    // Cross products x X y: (x1 y2 - x2 y1, x2 y0 - x0 y2, x0 y1 - x1 y0) and their
    // permanents (sums of the magnitudes of the products).
    const double a23 = y2 * z3, b23 = z2 * y3, c23 = z2 * x3, d23 = x2 * z3, e23 = x2 * y3,
                 f23 = y2 * x3;
    const double a13 = y1 * z3, b13 = z1 * y3, c13 = z1 * x3, d13 = x1 * z3, e13 = x1 * y3,
                 f13 = y1 * x3;
    const double a12 = y1 * z2, b12 = z1 * y2, c12 = z1 * x2, d12 = x1 * z2, e12 = x1 * y2,
                 f12 = y1 * x2;
    const double cx23 = a23 - b23, cy23 = c23 - d23, cz23 = e23 - f23;
    const double cx13 = a13 - b13, cy13 = c13 - d13, cz13 = e13 - f13;
    const double cx12 = a12 - b12, cy12 = c12 - d12, cz12 = e12 - f12;
    const double px23 = std::abs(a23) + std::abs(b23), py23 = std::abs(c23) + std::abs(d23),
                 pz23 = std::abs(e23) + std::abs(f23);
    const double px13 = std::abs(a13) + std::abs(b13), py13 = std::abs(c13) + std::abs(d13),
                 pz13 = std::abs(e13) + std::abs(f13);
    const double px12 = std::abs(a12) + std::abs(b12), py12 = std::abs(c12) + std::abs(d12),
                 pz12 = std::abs(e12) + std::abs(f12);
    const double det[4] = {x1 * cx23 + y1 * cy23 + z1 * cz23, -(x0 * cx23 + y0 * cy23 + z0 * cz23),
                           x0 * cx13 + y0 * cy13 + z0 * cz13, -(x0 * cx12 + y0 * cy12 + z0 * cz12)};
    const double ax0 = std::abs(x0), ay0 = std::abs(y0), az0 = std::abs(z0);
    const double perm[4] = {std::abs(x1) * px23 + std::abs(y1) * py23 + std::abs(z1) * pz23,
                            ax0 * px23 + ay0 * py23 + az0 * pz23,
                            ax0 * px13 + ay0 * py13 + az0 * pz13,
                            ax0 * px12 + ay0 * py12 + az0 * pz12};
    int64_t bits = 0;
    for (int k = 0; k < 4; ++k) {
      // kTiny: the relative bound ignores underflow; tiny determinants go to Orient3d.
      const double bound = kFaceSideBound * perm[k] + kTiny;
      bits |= (int64_t(det[k] > bound) << k) | (int64_t(-det[k] > bound) << (4 + k)) |
              (int64_t(!(std::abs(det[k]) > bound)) << (8 + k));
      if constexpr (kSlack) slack[k][l] = std::abs(det[k]) - 2 * bound;
    }
    b.bits[l] = bits;
  }
}

__attribute__((target_clones("avx2", "default"))) void FilterFaceSidesImpl(FaceSideBatch& b) {
  FaceSidesBody<false>(b, nullptr);
}

__attribute__((target_clones("avx2", "default"))) void FilterFaceSlackImpl(FaceSlackBatch& b) {
  FaceSidesBody<true>(b, b.slack);
}

// det[u, v, w] in doubles, and its permanent (the scale of its rounding error).
inline double FloatDeterminant(const double* u, const double* v, const double* w,
                               double* permanent) {
  const double vywz = v[1] * w[2], vzwy = v[2] * w[1];
  const double vzwx = v[2] * w[0], vxwz = v[0] * w[2];
  const double vxwy = v[0] * w[1], vywx = v[1] * w[0];
  *permanent = std::abs(u[0]) * (std::abs(vywz) + std::abs(vzwy)) +
               std::abs(u[1]) * (std::abs(vzwx) + std::abs(vxwz)) +
               std::abs(u[2]) * (std::abs(vxwy) + std::abs(vywx));
  return u[0] * (vywz - vzwy) + u[1] * (vzwx - vxwz) + u[2] * (vxwy - vywx);
}

// Orient3d's floating-point determinant det[b-a, c-a, d-a] and its permanent (the
// magnitude its error bound scales with); u = b - a, v = c - a are returned too.
struct FilteredDet {
  double det, permanent;
  double u[3], v[3];
};
inline FilteredDet Orient3dFilter(const double* a, const double* b, const double* c,
                                  const double* d) {
  FilteredDet f;
  double w[3];
  for (int k = 0; k < 3; ++k) f.u[k] = b[k] - a[k], f.v[k] = c[k] - a[k], w[k] = d[k] - a[k];
  f.det = FloatDeterminant(f.u, f.v, w, &f.permanent);
  return f;
}

}  // namespace

bool InExactRange(double x) {
  const double a = std::abs(x);
  return a == 0.0 || (a >= kMinExactCoordinate && a <= kMaxExactCoordinate);
}

const char* ExactRangeProblem(double x) {
  if (InExactRange(x)) return "";
  if (!std::isfinite(x)) return "is not a finite number";
  if (std::abs(x) > kMaxExactCoordinate)
    return "exceeds 2^250 (about 1.8e75) in magnitude, beyond the range where the exact "
           "predicates hold; rescale the mesh (and the eye) towards unit size";
  return "is nonzero but below 2^-250 (about 5.5e-76) in magnitude, beyond the range where "
         "the exact predicates hold; rescale the mesh (and the eye) towards unit size, or "
         "write the value as 0";
}

std::string FormatCoordinate(double x) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, x);  // shortest round trip
  return ec == std::errc() ? std::string(buf, end) : std::string("?");
}

void FilterFaceSides(FaceSideBatch& batch) { FilterFaceSidesImpl(batch); }

void FilterFaceSlack(FaceSlackBatch& batch) { FilterFaceSlackImpl(batch); }


double PlaneDistanceLowerBound(const double* a, const double* b, const double* c, const double* d) {
  // |det| = distance x |(b-a) x (c-a)|: the determinant less twice Orient3d's error bound
  // over an upper bound of the normal's length (its rounding is below 16 eps |u| |v|).
  const FilteredDet f = Orient3dFilter(a, b, c, d);
  const double det = f.det, permanent = f.permanent;
  const double ux = f.u[0], uy = f.u[1], uz = f.u[2], vx = f.v[0], vy = f.v[1], vz = f.v[2];
  const double slack = std::abs(det) - 2 * (kOrient3dBound * permanent + kTiny);
  if (!(slack > 0)) return 0;
  const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
  const double uv = std::sqrt((ux * ux + uy * uy + uz * uz) * (vx * vx + vy * vy + vz * vz));
  const double normal =
      (std::sqrt(nx * nx + ny * ny + nz * nz) + 16 * DBL_EPSILON * uv) * (1 + 1e-12);
  if (!(normal > 0)) return 0;
  return slack / normal * (1 - 1e-12);
}

double PlaneNormalUpperBound(const double* a, const double* b, const double* c) {
  // Each component of the float cross product of the rounded differences is within
  // 4 eps of its permanent (|u_y v_z| + |u_z v_y|, ...) of the exact one: add 8 eps of the
  // permanents' length, then round the result up.
  double u[3], v[3];
  for (int k = 0; k < 3; ++k) u[k] = b[k] - a[k], v[k] = c[k] - a[k];
  const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                       u[0] * v[1] - u[1] * v[0]};
  const double p[3] = {std::abs(u[1] * v[2]) + std::abs(u[2] * v[1]),
                       std::abs(u[2] * v[0]) + std::abs(u[0] * v[2]),
                       std::abs(u[0] * v[1]) + std::abs(u[1] * v[0])};
  // Lengths of vectors scaled by their largest component: no squares underflow.
  const double s = std::max({std::abs(n[0]), std::abs(n[1]), std::abs(n[2]), p[0], p[1], p[2]});
  if (!(s > 0)) return DBL_MIN;  // every product underflowed: |normal| < 4 * 2^-1074
  double len = 0, perm = 0;
  for (int k = 0; k < 3; ++k) len += (n[k] / s) * (n[k] / s), perm += (p[k] / s) * (p[k] / s);
  // 1e-300: the absolute rounding of subnormal products.
  return (std::sqrt(len) + 8 * DBL_EPSILON * std::sqrt(perm)) * s * (1 + 1e-9) + 1e-300;
}

int Orient3d(const double* a, const double* b, const double* c, const double* d) {
  CounterBlock& counters = Counters();
  Bump(counters.o3_calls);
  const FilteredDet f = Orient3dFilter(a, b, c, d);
  const double det = f.det, permanent = f.permanent;
  const double bound = kOrient3dBound * permanent + kTiny;
  if (det > bound) return 1;
  if (det < -bound) return -1;
  Bump(counters.o3_exact);
  CountExactFallback();
  if (SmallIntegers(a, b, c, d)) return det > 0 ? 1 : (det < 0 ? -1 : 0);
  // A grid face and an eye off the grid, the eye last (the face classification) or first
  // (the boundary phase's cone tests): (a, b, c, d) -> (b, c, d, a) is an odd permutation.
  if (SmallIntegerPoint(b) && SmallIntegerPoint(c)) {
    if (SmallIntegerPoint(a)) return SmallIntegerPlaneSide(a, b, c, d);
    if (SmallIntegerPoint(d)) return -SmallIntegerPlaneSide(b, c, d, a);
  }
  return Orient3dStageB(a, b, c, d, permanent);
}

int Orient2d(const double* a, const double* b, const double* c) {
  CounterBlock& counters = Counters();
  Bump(counters.o2_calls);
  const double left = (b[0] - a[0]) * (c[1] - a[1]);
  const double right = (b[1] - a[1]) * (c[0] - a[0]);
  const double det = left - right;
  const double bound = kOrient2dBound * (std::abs(left) + std::abs(right)) + kTiny;
  if (det > bound) return 1;
  if (det < -bound) return -1;
  Bump(counters.o2_exact);
  CountExactFallback();
  return Orient2dExact(a, b, c);
}

int OrientDirection(const double* a, const double* b, const double* c, const double* d) {
  CounterBlock& counters = Counters();
  Bump(counters.o3_calls);
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  double permanent;
  const double det = FloatDeterminant(u, v, d, &permanent);
  // The bound of Orient3d holds a fortiori: here the third row is exact, not a difference.
  const double bound = kOrient3dBound * permanent + kTiny;
  if (det > bound) return 1;
  if (det < -bound) return -1;
  Bump(counters.o3_exact);
  CountExactFallback();
  return OrientDirectionExact(a, b, c, d);
}

int PlanePerturbedSide(const double* a, const double* b, const double* c) {
  // n = (b - a) x (c - a); n . (e, e^2, e^3) takes the sign of n's first nonzero component,
  // and each component is a 2D orientation of the projection onto the other two axes.
  static constexpr int kAxes[3][2] = {{1, 2}, {2, 0}, {0, 1}};
  for (const auto& ax : kAxes) {
    const double pa[2] = {a[ax[0]], a[ax[1]]}, pb[2] = {b[ax[0]], b[ax[1]]},
                 pc[2] = {c[ax[0]], c[ax[1]]};
    if (const int s = Orient2d(pa, pb, pc); s != 0) return s;
  }
  return 0;
}

PredicateStats GetPredicateStats() {
  CounterRegistry& r = Registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  PredicateStats s = r.retired;
  for (const CounterBlock* block : r.live) {
    s.orient3d_calls += Load(block->o3_calls);
    s.orient3d_exact += Load(block->o3_exact);
    s.orient2d_calls += Load(block->o2_calls);
    s.orient2d_exact += Load(block->o2_exact);
  }
  return s;
}

void ResetPredicateStats() {
  CounterRegistry& r = Registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.retired = PredicateStats{};
  for (CounterBlock* block : r.live) {
    block->o3_calls.store(0, std::memory_order_relaxed);
    block->o3_exact.store(0, std::memory_order_relaxed);
    block->o2_calls.store(0, std::memory_order_relaxed);
    block->o2_exact.store(0, std::memory_order_relaxed);
  }
}

}  // namespace xmpvo
