// SPDX-License-Identifier: Apache-2.0
#include "render/splat_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <new>
#include <string>

#include "engine/util/parallel.h"
#include "engine/util/timer.h"
#include "render/segment_integral.h"
#include "render/tet_ray.h"

namespace xmpvo {

namespace {

constexpr uint32_t kTile = 32;        // pixels per tile side: a tile's buffers fit in L1
static_assert(kTile <= 32, "a tile row's alive pixels are one 32-bit mask");
constexpr size_t kBinChunk = 16384;   // order entries per binning chunk (fixed: deterministic)
constexpr uint32_t kMaxSide = 65535;  // tile and pixel boxes are 16-bit

// A cell's conservative footprint: pixel-centre rows and columns [x0, x1] x [y0, y1]
// (empty when x0 > x1 or y0 > y1), and its projected vertices when all lie in front of the
// eye (`bounded`); a cell crossing the eye's plane projects to an unbounded region, clamped
// to the image.
struct Footprint {
  int x0, x1, y0, y1;
  bool bounded;
  double px[4], py[4];
};

// Margin in pixels around projected coordinates: the clip decides exactly, so this only
// needs to cover the rounding of the projection.
double Margin(double a) { return 1e-6 + 1e-9 * std::abs(a); }

// Pixel-centre indices i with i + 0.5 in [lo, hi], clamped to [0, n - 1].
void CentreRange(double lo, double hi, uint32_t n, int* i0, int* i1) {
  const double a = std::ceil(std::clamp(lo - 0.5, -1.0, double(n)));
  const double b = std::floor(std::clamp(hi - 0.5, -1.0, double(n)));
  *i0 = std::max(0, int(a));
  *i1 = std::min(int(n) - 1, int(b));
}

bool ComputeFootprint(const double (&q)[4][3], const RayFrame& rf, Footprint* fp) {
  const double hx = rf.width / 2.0, hy = rf.height / 2.0;
  const double kx = hx / rf.frame.tan_half_x, ky = hy / rf.frame.tan_half_y;
  int positive = 0;
  for (int k = 0; k < 4; ++k) positive += q[k][2] > 0;
  if (positive == 0) return false;  // behind the eye's plane: no ray with t > 0 meets it
  const double inf = std::numeric_limits<double>::infinity();
  double xl = inf, xr = -inf, yl = inf, yr = -inf;
  fp->bounded = positive == 4;
  for (int k = 0; k < 4; ++k) {
    if (!(q[k][2] > 0)) continue;
    const double px = hx + kx * (q[k][0] / q[k][2]);
    const double py = hy - ky * (q[k][1] / q[k][2]);
    fp->px[k] = px, fp->py[k] = py;
    xl = std::min(xl, px), xr = std::max(xr, px), yl = std::min(yl, py), yr = std::max(yr, py);
  }
  if (!fp->bounded) {
    // Where an edge crosses the eye's plane the projection runs off to infinity, on the
    // side of that crossing point (both sides when it lies (nearly) on the view axis).
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        const double zi = q[i][2], zj = q[j][2];
        if (!(zi > 0) || zj > 0) continue;
        const double w = zi / (zi - zj);
        const double x0 = q[i][0] + (q[j][0] - q[i][0]) * w;
        const double y0 = q[i][1] + (q[j][1] - q[i][1]) * w;
        const double tol = 1e-9 * (std::abs(q[i][0]) + std::abs(q[j][0]) + std::abs(q[i][1]) +
                                   std::abs(q[j][1]) + zi - zj);
        if (x0 >= -tol) xr = inf;
        if (x0 <= tol) xl = -inf;
        if (y0 >= -tol) yl = -inf;  // up in the camera is up (smaller y) in the image
        if (y0 <= tol) yr = inf;
      }
  }
  CentreRange(xl - Margin(xl), xr + Margin(xr), rf.width, &fp->x0, &fp->x1);
  CentreRange(yl - Margin(yl), yr + Margin(yr), rf.height, &fp->y0, &fp->y1);
  return fp->x0 <= fp->x1 && fp->y0 <= fp->y1;
}

// The columns of row y (pixel centre y + 0.5) that a bounded footprint may cover: the
// projected tet is the convex hull of its 4 projected vertices, whose intersection with a
// line is spanned by that line's crossings of the 6 vertex pairs. The pairs' slopes are
// computed once per cell and tile (Build, on the first row that needs them), so that a row
// costs a multiply-add per pair instead of a division.
struct RowHull {
  bool ready = false;
  double ylo = 0, yhi = 0;
  double lo[6], hi[6], ya[6], xa[6], xb[6], slope[6];
  bool level[6];  // ya == yb: both ends count

  void Build(const Footprint& fp) {
    ready = true;
    ylo = std::min({fp.py[0], fp.py[1], fp.py[2], fp.py[3]});
    yhi = std::max({fp.py[0], fp.py[1], fp.py[2], fp.py[3]});
    int i = 0;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b, ++i) {
        ya[i] = fp.py[a], xa[i] = fp.px[a], xb[i] = fp.px[b];
        lo[i] = std::min(fp.py[a], fp.py[b]), hi[i] = std::max(fp.py[a], fp.py[b]);
        level[i] = fp.py[a] == fp.py[b];
        slope[i] = level[i] ? 0.0 : (fp.px[b] - fp.px[a]) / (fp.py[b] - fp.py[a]);
      }
  }
};

void RowSpan(const Footprint& fp, RowHull& hull, uint32_t y, uint32_t width, int* x0, int* x1) {
  if (!fp.bounded) {
    *x0 = fp.x0, *x1 = fp.x1;
    return;
  }
  if (!hull.ready) hull.Build(fp);
  const double yc = std::clamp(double(y) + 0.5, hull.ylo, hull.yhi);
  double xl = std::numeric_limits<double>::infinity(), xr = -xl;
  for (int i = 0; i < 6; ++i) {
    if (!(hull.lo[i] <= yc && yc <= hull.hi[i])) continue;
    double xa = hull.xa[i], xb = hull.xb[i];
    if (!hull.level[i]) xa = xb = xa + (yc - hull.ya[i]) * hull.slope[i];
    xl = std::min({xl, xa, xb}), xr = std::max({xr, xa, xb});
  }
  CentreRange(xl - Margin(xl), xr + Margin(xr), width, x0, x1);
  *x0 = std::max(*x0, fp.x0), *x1 = std::min(*x1, fp.x1);
}

// The candidate columns of row y in the tile [X0, X1): the row's span, or the whole
// bounding box for footprints at most 8 columns wide in the tile (one vector step covers
// them anyway; the clip decides).
inline void RowColumns(const Footprint& fp, RowHull& hull, uint32_t y, uint32_t width,
                       uint32_t X0, uint32_t X1, int* x0, int* x1) {
  *x0 = std::max(fp.x0, int(X0)), *x1 = std::min(fp.x1, int(X1) - 1);
  if (*x1 - *x0 < 8) return;
  RowSpan(fp, hull, y, width, x0, x1);
  *x0 = std::max(*x0, int(X0)), *x1 = std::min(*x1, int(X1) - 1);
}

// A cell's footprint box in pixels (Footprint's x0..y1), kept from binning to compositing:
// its tiles, and what a tile that has stopped skips of it.
struct PixelBox {
  uint16_t x0, x1, y0, y1;  // inclusive; x0 > x1 when the cell covers no pixel
};

// One tile's accumulators, front to back, struct of arrays so that a run of 8 pixels of a
// row is one vector: premultiplied colour C and transmittance T (C += T c, T *= 1 - a).
// Rows are padded by 8 so that a run's vector loads never leave the buffers.
constexpr uint32_t kRow = kTile + 8;
struct TileBuffers {
  alignas(64) float c[3][kTile * kRow];
  alignas(64) float t[kTile * kRow];
  alignas(64) double len[kTile * kRow];  // |(sx, sy, 1)|: segment length per unit depth
  alignas(64) double sx[kRow];
  double sy[kTile];
  uint8_t hit[kTile * kRow];
  uint32_t alive_rows[kTile];  // per row, bit x - X0: that pixel has not terminated
};

struct TileCounters {
  uint64_t fragments = 0, skipped = 0, terminated = 0;
  uint32_t alive = 0;  // pixels of the tile not yet terminated
};

// The cell as the tile kernel needs it: the clip, the footprint and the pieces of the
// transfer function its scalar range spans (up to kMaxPieces; beyond, the scalar
// Integrate), with the breakpoints between them.
constexpr int kMaxPieces = 16;
// A step of 8 pixels with at least this many unsplit one-piece segments is integrated and
// composited with lane = pixel; sparser steps (small cells, footprint edges) go through the
// queue, which fills its vector across rows.
constexpr int kDirectLanes = 4;
struct CellWork {
  TetClip clip;
  Footprint fp;
  int num_pieces = 0;
  TfPiece pieces[kMaxPieces];
  double breaks[kMaxPieces];
  // Pieces with zero opacity throughout (b = 1 at both nodes, exactly): a segment part there
  // adds nothing (the integral is 0: alpha = 0 and no colour), so it is not integrated.
  bool zero[kMaxPieces];
  // Pieces whose 1 - a varies by more than a factor 2 between their nodes: a part there may
  // need splitting where 1 - a halves (HalvingParts), as SegmentIntegral8 requires.
  bool steep[kMaxPieces];
};

// The 1 - a of a piece at scalar s (as SegmentIntegral8 interpolates it, in double).
inline double PieceB(const TfPiece& pc, float s) {
  const double w = std::clamp((double(s) - pc.x0) * pc.inv_dx, 0.0, 1.0);
  return double(pc.b0) + w * double(pc.db);
}

// Whether a part from sf to sb of a piece has 1 - a varying by more than a factor 2 (the
// Gauss rule of the integral needs ln b's singularity a part length away). The part's own
// ends decide: most parts of a steep piece are short enough to need no split.
inline bool NeedsHalving(const TfPiece& pc, float sf, float sb) {
  const double bf = PieceB(pc, sf), bb = PieceB(pc, sb);
  return std::max(bf, bb) > 2 * std::min(bf, bb);
}

// An upper bound of -ln x for x in (0, 1] (within 0.06 of it), without a log: x = m 2^e with
// m in [1/2, 1), and -ln m lies under its chord 2 ln 2 (1 - m) on that interval (convex).
inline float NegLogUpper(float x) {
  int32_t bits;
  __builtin_memcpy(&bits, &x, sizeof bits);
  const int e = ((bits >> 23) & 0xff) - 126;
  const int32_t mb = (bits & 0x007fffff) | (126 << 23);
  float m;
  __builtin_memcpy(&m, &mb, sizeof m);
  return 0.693147182f * (2 * (1 - m) - float(e));
}

// A part from sf to sb (length len) of a steep piece whose 1 - a goes from bf to bb,
// more than a factor 2: split where 1 - a halves from the part's larger end (HalvingCuts,
// as TransferFunction::Integrate splits). The sub-parts' back scalars, lengths and optical
// depth bounds, front to back, into s_back, length and bound (kMaxHalvingCuts + 1 each);
// their number. Out of line: rare, and inlined copies slowed the kernel's common path.
__attribute__((noinline)) int HalvingParts(const TfPiece& pc, float sf, float sb, float len,
                                           double bf, double bb, float* s_back, float* length,
                                           float* bound) {
  double cut_v[kMaxHalvingCuts], cut_b[kMaxHalvingCuts];
  const int n = HalvingCuts(bf, bb, cut_v, cut_b);
  // b is linear in s along the part: the cuts' s and lengths by interpolation.
  double v0 = 0, b0 = bf;
  for (int j = 0; j <= n; ++j) {
    const double bv = j == n ? bb : cut_b[j];
    const double v = j == n ? 1.0 : cut_v[j];
    s_back[j] = j == n ? sb : float(double(sf) + v * (double(sb) - double(sf)));
    length[j] = float(double(len) * (v - v0));
    bound[j] = length[j] * pc.inv_unit * (NegLogUpper(float(std::min(b0, bv))) + 1e-6f);
    v0 = v, b0 = bv;
  }
  return n + 1;
}

// A cell's queued segment parts (scalar at both ends, length, pixel, piece; kScalar: the
// scalar Integrate), integrated 8 at a time, and the pieces of their lanes.
struct SegmentQueue {
  static constexpr uint8_t kScalar = 255;
  alignas(32) float sf[8], sb[8], len[8], rgba[4][8];
  uint32_t p[8];
  uint8_t piece[8];
  int n = 0;
  PieceLanes single;  // the cell's piece when it has one
  // The lanes' pieces of the last multi-piece batch (byte l: piece of lane l, 0xfe unused):
  // consecutive batches mostly repeat them, and then keep their PieceLanes.
  PieceLanes multi;
  uint64_t multi_key = ~uint64_t(0);
};

// Integrates and composites the first `count` (<= 8) queued segments, in queue order (a
// fragment's parts follow each other, front first), and empties the queue. Out of line
// (its own AVX2 clone): inlined at every place a part is queued, its copies made the
// kernel's code larger than the instruction cache.
__attribute__((target_clones("avx2", "default"), noinline)) void FlushQueue(
    const CellWork& w, const TransferFunction& tf, float t_min, int count, SegmentQueue& q,
    TileBuffers& tb, TileCounters& cnt) {
  constexpr uint8_t kScalar = SegmentQueue::kScalar;
  uint32_t lanes = 0;
  for (int l = 0; l < count; ++l) lanes |= uint32_t(q.piece[l] != kScalar) << l;
  uint32_t rest = ((1u << count) - 1) & ~lanes;
  if (lanes) {
    if (w.num_pieces == 1) {
      rest |= SegmentIntegral8(q.single, q.sf, q.sb, q.len, lanes, q.rgba);
    } else {
      uint64_t key = 0;
      for (int l = 0; l < 8; ++l)
        key |= uint64_t((lanes >> l & 1) ? q.piece[l] : uint8_t(0xfe)) << (8 * l);
      if (key != q.multi_key) {
        const TfPiece* lp[8];
        for (int l = 0; l < 8; ++l)
          lp[l] = (lanes >> l & 1) ? &w.pieces[q.piece[l]] : &w.pieces[0];
        q.multi.Fill(lp);
        q.multi_key = key;
      }
      rest |= SegmentIntegral8(q.multi, q.sf, q.sb, q.len, lanes, q.rgba);
    }
  }
  for (uint32_t m = rest; m; m &= m - 1) {
    const int l = __builtin_ctz(m);
    const Rgba v = tf.Integrate(q.sf[l], q.sb[l], q.len[l]);
    for (int k = 0; k < 4; ++k) q.rgba[k][l] = v[k];
  }
  for (int l = 0; l < count; ++l) {
    const uint32_t p = q.p[l];
    const float T = tb.t[p];
    for (int k = 0; k < 3; ++k) tb.c[k][p] += T * q.rgba[k][l];
    const float T_new = T * (1.0f - q.rgba[3][l]);
    tb.t[p] = T_new;
    if (T_new < t_min && !(T < t_min)) {
      ++cnt.terminated, --cnt.alive;
      tb.alive_rows[p / kRow] &= ~(1u << (p % kRow));
    }
  }
  q.n = 0;
}

// Lane masks as bits.
using simd::Bits;
__attribute__((always_inline)) inline uint32_t Bits(simd::L4 m) {
  const simd::L4 b = m & simd::L4{1, 2, 4, 8};
  return uint32_t(b[0] | b[1] | b[2] | b[3]);
}

// Composites one cell into one tile, a row at a time, 8 pixels per step: the clip and the
// scalars in double exactly as ClipRay and ScalarAt round them (same operations, no FMA in
// either clone), so ownership and segments are the scalar code's. The cell's fragments
// (pixels with a non-empty segment; all distinct) queue up across rows and are integrated
// 8 at a time (SegmentIntegral8; the scalar Integrate for the lanes it leaves and for cells
// spanning several pieces), so that small cells fill the vector too; then composited front
// to back in float. Pixels that have terminated (T < t_min) are skipped and counted.
__attribute__((target_clones("avx2", "default"))) void CompositeCell(
    const CellWork& w, const RayFrame& rf, const TransferFunction& tf, uint32_t X0, uint32_t Y0,
    uint32_t X1, uint32_t Y1, float t_min, TileBuffers& tb, TileCounters& cnt) {
  using simd::D4;
  using simd::F4;
  using simd::F8;
  using simd::L4;
  const TetClip& c = w.clip;
  const Footprint& fp = w.fp;
  const int ry0 = std::max<int>(fp.y0, int(Y0)), ry1 = std::min<int>(fp.y1, int(Y1) - 1);
  const bool exact_planes = c.eye_plane != 0;
  constexpr uint8_t kScalar = SegmentQueue::kScalar;
  // One step's segments (lane l: pixel xs + l) and their colours, for the lane = pixel path.
  alignas(32) float vsf[8] = {}, vsb[8] = {}, vlen[8] = {}, rgba8[4][8];
  const int np = w.num_pieces;
  SegmentQueue q;
  if (np == 1) q.single.Fill(w.pieces[0]);
  auto push1 = [&](float sf, float sb, float len, uint32_t p, uint8_t piece)
                   __attribute__((always_inline)) {
    const int nq = q.n;
    q.sf[nq] = sf, q.sb[nq] = sb, q.len[nq] = len, q.p[nq] = p, q.piece[nq] = piece;
    if (++q.n == 8) FlushQueue(w, tf, t_min, 8, q, tb, cnt);
  };
  // A segment in one piece given a bound of its optical depth; one that may be thicker
  // than SegmentIntegral8 takes (> 0.9) as equal parts in s, each below 0.9 (composited in
  // turn: exact for the model), up to 64 parts. One push1 call site (and push one
  // push_thin call site): every inlined copy adds to the kernel's code.
  auto push_thin = [&](float sf, float sb, float len, float bound, uint32_t p, uint8_t piece)
                       __attribute__((always_inline)) {
    const int n = bound > 0.9f && bound < 57.6f ? int(bound / 0.9f) + 1 : 1;
    const float part = n == 1 ? len : len / float(n);
    for (int j = 0; j < n; ++j)
      push1(j == 0 ? sf : sf + (sb - sf) * (float(j) / float(n)),
            j + 1 == n ? sb : sf + (sb - sf) * (float(j + 1) / float(n)), part, p, piece);
  };
  // A segment in one piece. Its optical depth is bounded by the piece's largest extinction,
  // or where that is not small enough (sloped pieces) by the larger one at its own ends;
  // on a steep piece, a segment whose own 1 - a varies by more than a factor 2 goes in
  // parts split where it halves (HalvingParts). Then each part thin.
  auto push = [&](float sf, float sb, float len, uint32_t p, uint8_t piece)
                  __attribute__((always_inline)) {
    if (piece == kScalar) return push1(sf, sb, len, p, piece);
    if (w.zero[piece]) return;  // no extinction on the piece: colour and T stay as they are
    const TfPiece& pc = w.pieces[piece];
    float ends[kMaxHalvingCuts + 1], lens[kMaxHalvingCuts + 1], bounds[kMaxHalvingCuts + 1];
    int n = 1;
    ends[0] = sb, lens[0] = len, bounds[0] = len * pc.inv_unit * pc.max_neg_log;
    if (w.steep[piece] || (bounds[0] > 0.9f && pc.db != 0)) {
      const double bf = PieceB(pc, sf), bb = PieceB(pc, sb);
      const double hi = std::max(bf, bb), lo = std::min(bf, bb);
      if (w.steep[piece] && hi > 2 * lo) {
        n = HalvingParts(pc, sf, sb, len, bf, bb, ends, lens, bounds);
      } else if (bounds[0] > 0.9f) {
        bounds[0] = std::min(bounds[0], len * pc.inv_unit * (NegLogUpper(float(lo)) + 1e-6f));
      }
    }
    for (int j = 0; j < n; ++j)
      push_thin(j == 0 ? sf : ends[j - 1], ends[j], lens[j], bounds[j], p, piece);
  };
  // A fragment: whole in one piece, or split at the breakpoints it crosses (front to
  // back, the pieces chosen as Integrate chooses them).
  auto add = [&](float sf, float sb, float len, uint32_t p) __attribute__((always_inline)) {
    ++cnt.fragments;
    tb.hit[p] = 1;
    if (np <= 1) return push(sf, sb, len, p, np == 1 ? uint8_t(0) : kScalar);
    if (sb >= sf) {  // up (or constant): the piece with breaks[i - 1] <= sf < breaks[i]
      int i = 0;
      while (i < np - 1 && w.breaks[i] <= sf) ++i;
      if (i == np - 1 || !(sb > w.breaks[i])) return push(sf, sb, len, p, uint8_t(i));
      const double scale = double(len) / (double(sb) - sf);
      double s = sf;
      for (; i < np - 1 && sb > w.breaks[i]; ++i) {
        push(float(s), float(w.breaks[i]), float((w.breaks[i] - s) * scale), p, uint8_t(i));
        s = w.breaks[i];
      }
      return push(float(s), sb, float((sb - s) * scale), p, uint8_t(i));
    }
    // down: the piece with breaks[i - 1] < sf <= breaks[i]
    int i = 0;
    while (i < np - 1 && w.breaks[i] < sf) ++i;
    if (i == 0 || !(sb < w.breaks[i - 1])) return push(sf, sb, len, p, uint8_t(i));
    const double scale = double(len) / (double(sf) - sb);
    double s = sf;
    for (; i > 0 && sb < w.breaks[i - 1]; --i) {
      push(float(s), float(w.breaks[i - 1]), float((s - w.breaks[i - 1]) * scale), p,
           uint8_t(i));
      s = w.breaks[i - 1];
    }
    return push(float(s), sb, float((s - sb) * scale), p, uint8_t(i));
  };
  RowHull hull;
  for (int y = ry0; y <= ry1; ++y) {
    int x0, x1;
    RowColumns(fp, hull, uint32_t(y), rf.width, X0, X1, &x0, &x1);
    if (x0 > x1) continue;
    const double sy = tb.sy[y - Y0];
    double row[4];  // n[k][1] * sy + n[k][2], as ClipRay groups it
    for (int k = 0; k < 4; ++k) row[k] = c.n[k][1] * sy + c.n[k][2];
    const double grow = c.g[1] * sy + c.g[2];
    for (int xs = x0; xs <= x1; xs += 8) {
      const uint32_t p0 = uint32_t(y - Y0) * kRow + uint32_t(xs - X0);
      const int n_lanes = std::min(8, x1 - xs + 1);
      const uint32_t in_span = (1u << n_lanes) - 1;
      F8 T;
      __builtin_memcpy(&T, &tb.t[p0], sizeof T);
      const uint32_t live = Bits(T >= t_min) & in_span;
      cnt.skipped += uint64_t(__builtin_popcount(in_span & ~live));
      if (!live) continue;
      // Two halves of 4 doubles (8-lane doubles would be split element-wise).
      uint32_t valid8 = 0;
      for (int h = 0; h < 8; h += 4) {
        const uint32_t live4 = live >> h & 15;
        if (!live4) continue;
        D4 sx, t_in, t_out;
        __builtin_memcpy(&sx, &tb.sx[xs - X0 + h], sizeof sx);
        uint32_t valid = 0;
        if (!exact_planes) [[likely]] {
          D4 lo = D4{}, hi = D4{} + std::numeric_limits<double>::infinity();
          L4 outside = L4{};
          for (int k = 0; k < 4; ++k) {
            const D4 den = c.n[k][0] * sx + row[k];
            const D4 r = c.off[k] / den;
            lo = (den < 0) & (r > lo) ? r : lo;
            hi = (den > 0) & (r < hi) ? r : hi;
            if (c.off[k] < 0) outside |= den == 0;
          }
          valid = Bits((hi > lo) & ~outside);
          t_in = lo, t_out = hi;
        } else {
          for (int l = 0; l < 4; ++l) {
            double a = 0, b = 0;
            if ((live4 >> l & 1) && ClipRay(c, rf, sx[l], sy, &a, &b)) valid |= 1u << l;
            t_in[l] = a, t_out[l] = b;
          }
        }
        valid &= live4;
        if (!valid) continue;
        // ScalarAt and the length, lane-wise as the scalar code rounds them.
        const D4 gx = c.g[0] * sx + grow;
        F4 fs = __builtin_convertvector(c.s0 + t_in * gx, F4);
        F4 fb = __builtin_convertvector(c.s0 + t_out * gx, F4);
        fs = fs < c.s_lo ? F4{} + c.s_lo : (c.s_hi < fs ? F4{} + c.s_hi : fs);
        fb = fb < c.s_lo ? F4{} + c.s_lo : (c.s_hi < fb ? F4{} + c.s_hi : fb);
        D4 lf;
        __builtin_memcpy(&lf, &tb.len[p0 + uint32_t(h)], sizeof lf);
        const F4 fl = __builtin_convertvector((t_out - t_in) * lf, F4);
        __builtin_memcpy(&vsf[h], &fs, sizeof fs);
        __builtin_memcpy(&vsb[h], &fb, sizeof fb);
        __builtin_memcpy(&vlen[h], &fl, sizeof fl);
        valid8 |= valid << h;
      }
      if (!valid8) continue;
      // One piece: the step's unsplit segments are integrated and composited with lane =
      // pixel (the same operations per segment as the queue, so the same bits); the queue
      // takes the rest, and steps with too few segments to fill a vector (small cells).
      uint32_t direct = 0;
      if (np == 1) {
        F8 len8;
        __builtin_memcpy(&len8, vlen, sizeof len8);
        const F8 bound = (len8 * w.pieces[0].inv_unit) * w.pieces[0].max_neg_log;
        direct = valid8 & ~simd::Bits((bound > 0.9f) & (bound < 57.6f));
        if (w.steep[0])
          for (uint32_t m = direct; m; m &= m - 1) {
            const int l = __builtin_ctz(m);
            if (NeedsHalving(w.pieces[0], vsf[l], vsb[l])) direct &= ~(1u << l);
          }
        if (__builtin_popcount(direct) < kDirectLanes) direct = 0;
      }
      if (direct) {
        cnt.fragments += uint64_t(__builtin_popcount(direct));
        const uint32_t rest = SegmentIntegral8(q.single, vsf, vsb, vlen, direct, rgba8);
        for (uint32_t m = rest; m; m &= m - 1) {
          const int l = __builtin_ctz(m);
          const Rgba v = tf.Integrate(vsf[l], vsb[l], vlen[l]);
          for (int k = 0; k < 4; ++k) rgba8[k][l] = v[k];
        }
        // Lanes outside `direct` have rgba 0: C + T 0 and T (1 - 0) leave them unchanged.
        for (int k = 0; k < 3; ++k) {
          F8 C, r;
          __builtin_memcpy(&C, &tb.c[k][p0], sizeof C);
          __builtin_memcpy(&r, rgba8[k], sizeof r);
          C += T * r;
          __builtin_memcpy(&tb.c[k][p0], &C, sizeof C);
        }
        F8 a;
        __builtin_memcpy(&a, rgba8[3], sizeof a);
        const F8 T_new = T * (1.0f - a);
        __builtin_memcpy(&tb.t[p0], &T_new, sizeof T_new);
        for (uint32_t m = direct; m; m &= m - 1) tb.hit[p0 + uint32_t(__builtin_ctz(m))] = 1;
        const uint32_t ended = simd::Bits(T_new < t_min) & direct;
        if (ended) {
          cnt.terminated += uint64_t(__builtin_popcount(ended));
          cnt.alive -= uint32_t(__builtin_popcount(ended));
          tb.alive_rows[y - int(Y0)] &= ~(ended << uint32_t(xs - int(X0)));
        }
      }
      for (uint32_t m = valid8 & ~direct; m; m &= m - 1) {
        const int l = __builtin_ctz(m);
        add(vsf[l], vsb[l], vlen[l], p0 + uint32_t(l));
      }
    }
  }
  if (q.n > 0) FlushQueue(w, tf, t_min, q.n, q, tb, cnt);
}


// The pixels of a cell's box in a tile it was binned to: what the tile skips of a cell it no
// longer walks once all its pixels have terminated (no clip, no footprint: an upper bound of
// the candidates RowColumns would give).
uint64_t CountBoxPixels(const PixelBox& b, uint32_t X0, uint32_t Y0, uint32_t X1, uint32_t Y1) {
  const int x0 = std::max<int>(b.x0, int(X0)), x1 = std::min<int>(b.x1, int(X1) - 1);
  const int y0 = std::max<int>(b.y0, int(Y0)), y1 = std::min<int>(b.y1, int(Y1) - 1);
  return x0 <= x1 && y0 <= y1 ? uint64_t(x1 - x0 + 1) * uint64_t(y1 - y0 + 1) : 0;
}

// Whether some pixel of the cell's box in the tile has not terminated: a cell over
// terminated pixels only is skipped before its clip is even built.
bool BoxHasAlivePixel(const PixelBox& b, const uint32_t* alive_rows, uint32_t X0, uint32_t Y0,
                      uint32_t X1, uint32_t Y1) {
  const int x0 = std::max<int>(b.x0, int(X0)), x1 = std::min<int>(b.x1, int(X1) - 1);
  const int y0 = std::max<int>(b.y0, int(Y0)), y1 = std::min<int>(b.y1, int(Y1) - 1);
  if (x0 > x1 || y0 > y1) return false;
  const uint32_t bits = uint32_t(x1 - x0 + 1);
  const uint32_t cols = (bits >= 32 ? ~0u : (1u << bits) - 1) << uint32_t(x0 - int(X0));
  uint32_t any = 0;
  for (int y = y0; y <= y1; ++y) any |= alive_rows[y - int(Y0)] & cols;
  return any != 0;
}

}  // namespace

Result<Image> RenderSplat(const TetMesh& mesh, const std::vector<uint32_t>& order_tets,
                          const RenderSettings& settings, RenderStats* stats) {
  Timer timer;
  CameraFrame frame;
  if (Status st = CheckRenderSettings(mesh, settings, "splat render", &frame); !st.ok()) return st;
  const Camera& cam = settings.camera;
  if (cam.width > kMaxSide || cam.height > kMaxSide)
    return Status::Error("splat render: image " + std::to_string(cam.width) + "x" +
                         std::to_string(cam.height) + " is larger than " +
                         std::to_string(kMaxSide) + " pixels per side");
  const uint32_t nt = mesh.num_tets();
  const size_t n = order_tets.size();
  try {
    {
      std::vector<uint8_t> seen(nt, 0);
      for (size_t i = 0; i < n; ++i) {
        const uint32_t t = order_tets[i];
        if (t >= nt)
          return Status::Error("splat render: order entry " + std::to_string(i) + " is tet " +
                               std::to_string(t) + " but " + mesh.source + " has " +
                               std::to_string(nt) + " tets");
        if (seen[t])
          return Status::Error("splat render: tet " + std::to_string(t) + " (input cell " +
                               std::to_string(mesh.tet_input[t]) +
                               ") is listed twice in the order (second time at entry " +
                               std::to_string(i) + ")");
        seen[t] = 1;
      }
    }
    const RayFrame rf(cam, frame);
    const float* scalar = settings.scalar->values.data();
    const bool per_tet = settings.scalar->per_tet;
    const TransferFunction& tf = *settings.transfer;
    const uint32_t tiles_x = (cam.width + kTile - 1) / kTile;
    const uint32_t tiles_y = (cam.height + kTile - 1) / kTile;
    const size_t num_tiles = size_t(tiles_x) * tiles_y;

    // Binning, deterministic for any thread count: per chunk of the order, count the cells
    // of each tile; prefix sums over (tile, chunk) give every chunk its slots in each tile's
    // list, which it fills in order. Cells whose scalar range has zero opacity (exactly:
    // TransferFunction::ZeroOpacityOn) go in no list.
    const size_t chunks = (n + kBinChunk - 1) / kBinChunk;
    // Big per-frame buffers are left uninitialized (default-initialized PODs) so that their
    // pages are first touched by the parallel loops that fill them, not zeroed by one thread
    // (a first touch is costly: docs/design-notes.md, engine/util/memory.h).
    std::unique_ptr<PixelBox[]> box(new PixelBox[n]);
    std::vector<uint32_t> counts(chunks * num_tiles, 0);
    std::vector<uint64_t> chunk_empty(chunks, 0);
    ParallelFor<size_t>(0, chunks, 1, [&](size_t chunk) {
      uint32_t* count = &counts[chunk * num_tiles];
      double q[4][3];
      Footprint fp;
      for (size_t i = chunk * kBinChunk; i < std::min(n, (chunk + 1) * kBinChunk); ++i) {
        const uint32_t t = order_tets[i];
        const uint32_t* v = mesh.tet(t);
        float lo, hi;
        if (per_tet) {
          lo = hi = scalar[t];
        } else {
          lo = std::min({scalar[v[0]], scalar[v[1]], scalar[v[2]], scalar[v[3]]});
          hi = std::max({scalar[v[0]], scalar[v[1]], scalar[v[2]], scalar[v[3]]});
        }
        if (tf.ZeroOpacityOn(lo, hi)) {
          box[i] = {1, 0, 1, 0};
          ++chunk_empty[chunk];
          continue;
        }
        for (int k = 0; k < 4; ++k) rf.ToCamera(mesh.position(v[k]), q[k]);
        if (!ComputeFootprint(q, rf, &fp)) {
          box[i] = {1, 0, 1, 0};
          continue;
        }
        box[i] = {uint16_t(fp.x0), uint16_t(fp.x1), uint16_t(fp.y0), uint16_t(fp.y1)};
        for (uint32_t ty = uint32_t(fp.y0) / kTile; ty <= uint32_t(fp.y1) / kTile; ++ty)
          for (uint32_t tx = uint32_t(fp.x0) / kTile; tx <= uint32_t(fp.x1) / kTile; ++tx)
            ++count[size_t(ty) * tiles_x + tx];
      }
    });
    std::vector<uint64_t> tile_begin(num_tiles + 1, 0);
    {
      uint64_t total = 0;
      for (size_t tile = 0; tile < num_tiles; ++tile) {
        tile_begin[tile] = total;
        for (size_t chunk = 0; chunk < chunks; ++chunk) {
          const uint32_t c = counts[chunk * num_tiles + tile];
          counts[chunk * num_tiles + tile] = static_cast<uint32_t>(total - tile_begin[tile]);
          total += c;
        }
      }
      tile_begin[num_tiles] = total;
    }
    std::unique_ptr<uint32_t[]> list(new uint32_t[tile_begin[num_tiles]]);
    ParallelFor<size_t>(0, chunks, 1, [&](size_t chunk) {
      uint32_t* cursor = &counts[chunk * num_tiles];
      for (size_t i = chunk * kBinChunk; i < std::min(n, (chunk + 1) * kBinChunk); ++i) {
        const PixelBox b = box[i];
        if (b.x0 > b.x1) continue;
        for (uint32_t ty = b.y0 / kTile; ty <= b.y1 / kTile; ++ty)
          for (uint32_t tx = b.x0 / kTile; tx <= b.x1 / kTile; ++tx) {
            const size_t tile = size_t(ty) * tiles_x + tx;
            list[tile_begin[tile] + cursor[tile]++] = static_cast<uint32_t>(i);
          }
      }
    });
    counts = {};

    // Tiles composite their lists front to back (the order reversed), independently, each
    // until all its pixels have terminated; a tile no cell covers is background only.
    Image image(cam.width, cam.height);
    std::vector<TileCounters> tile_counts(num_tiles);
    std::vector<uint64_t> tile_covered(num_tiles, 0);
    const std::array<float, 4> bg = settings.background;
    const float t_min = static_cast<float>(settings.min_transmittance);
    ParallelForChunks<size_t>(0, num_tiles, 1, [&](size_t tlo, size_t thi) {
      std::unique_ptr<TileBuffers> tbp(new TileBuffers);
      TileBuffers& tb = *tbp;
      // Lanes past a tile's last column read these: finite values, never used.
      std::fill(std::begin(tb.sx), std::end(tb.sx), 0.0);
      std::fill(std::begin(tb.len), std::end(tb.len), 1.0);
      CellWork w;
      for (size_t tile = tlo; tile < thi; ++tile) {
        const uint32_t tx = uint32_t(tile % tiles_x), ty = uint32_t(tile / tiles_x);
        const uint32_t X0 = tx * kTile, Y0 = ty * kTile;
        const uint32_t X1 = std::min(X0 + kTile, cam.width), Y1 = std::min(Y0 + kTile, cam.height);
        const size_t used = size_t(Y1 - Y0) * kRow;
        for (int k = 0; k < 3; ++k) std::fill(tb.c[k], tb.c[k] + used, 0.0f);
        std::fill(tb.t, tb.t + used, 1.0f);
        std::fill(tb.hit, tb.hit + used, uint8_t(0));
        for (uint32_t x = X0; x < X1; ++x) tb.sx[x - X0] = rf.Sx(x);
        for (uint32_t y = Y0; y < Y1; ++y) tb.sy[y - Y0] = rf.Sy(y);
        for (uint32_t y = Y0; y < Y1; ++y)
          for (uint32_t x = X0; x < X1; ++x)
            tb.len[(y - Y0) * kRow + (x - X0)] =
                RayFrame::LengthFactor(tb.sx[x - X0], tb.sy[y - Y0]);
        TileCounters cnt;
        cnt.alive = (X1 - X0) * (Y1 - Y0);
        for (uint32_t y = Y0; y < Y1; ++y)
          tb.alive_rows[y - Y0] = X1 - X0 >= 32 ? ~0u : (1u << (X1 - X0)) - 1;
        uint64_t e = tile_begin[tile + 1];
        for (; e > tile_begin[tile] && cnt.alive > 0; --e) {
          const PixelBox& b = box[list[e - 1]];
          if (!BoxHasAlivePixel(b, tb.alive_rows, X0, Y0, X1, Y1)) {
            cnt.skipped += CountBoxPixels(b, X0, Y0, X1, Y1);
            continue;
          }
          MakeTetClip(mesh, scalar, per_tet, rf, order_tets[list[e - 1]], &w.clip);
          if (!ComputeFootprint(w.clip.q, rf, &w.fp)) continue;
          w.num_pieces = tf.PiecesOn(w.clip.s_lo, w.clip.s_hi, w.pieces, w.breaks, kMaxPieces);
          for (int k = 0; k < w.num_pieces; ++k) {
            const TfPiece& pc = w.pieces[k];
            w.zero[k] = pc.a0 == 0 && pc.db == 0;
            const double b1 = double(pc.b0) + double(pc.db);
            w.steep[k] = std::max<double>(pc.b0, b1) > 2 * std::min<double>(pc.b0, b1);
          }
          CompositeCell(w, rf, tf, X0, Y0, X1, Y1, t_min, tb, cnt);
        }
        // The cells behind a tile whose pixels have all terminated: counted, not composited.
        for (; e > tile_begin[tile]; --e) cnt.skipped += CountBoxPixels(box[list[e - 1]], X0, Y0, X1, Y1);
        uint64_t covered = 0;
        for (uint32_t y = Y0; y < Y1; ++y)
          for (uint32_t x = X0; x < X1; ++x) {
            const size_t p = size_t(y - Y0) * kRow + (x - X0);
            const float T = tb.t[p];
            float* o = image.pixel(x, y);
            for (int k = 0; k < 3; ++k) o[k] = tb.c[k][p] + T * bg[k];
            o[3] = (1.0f - T) + T * bg[3];
            covered += tb.hit[p];
          }
        tile_counts[tile] = cnt;
        tile_covered[tile] = covered;
      }
    });
    if (stats) {
      *stats = RenderStats();
      stats->pixels = image.num_pixels();
      for (size_t tile = 0; tile < num_tiles; ++tile) {
        stats->cell_fragments += tile_counts[tile].fragments;
        stats->skipped_fragments += tile_counts[tile].skipped;
        stats->terminated_pixels += tile_counts[tile].terminated;
        stats->covered_pixels += tile_covered[tile];
      }
      for (uint64_t c : chunk_empty) stats->empty_cells += c;
      stats->render_ms = timer.ms();
    }
    return image;
  } catch (const std::bad_alloc&) {
    return Status::Error("splat render of " + mesh.source + " at " + std::to_string(cam.width) +
                         "x" + std::to_string(cam.height) + ": out of memory");
  }
}

}  // namespace xmpvo
