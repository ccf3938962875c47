// SPDX-License-Identifier: Apache-2.0
// SegmentIntegral8: TransferFunction::Integrate for 8 segments at once, each inside one
// linear piece of the transfer function with 1 - a within a factor 2 along it, in float SIMD (GCC vector extensions,
// so the same code runs as AVX2 or SSE2, whichever clone of the caller runs: see
// render/splat_renderer.cpp). It evaluates the same formula as the scalar path for the
// common case (optical depth <= 1: one 4-node Gauss-Legendre part):
//   tau = kappa * int_0^1 -ln b(u) du        (closed form / series, as MeanNegLog)
//   alpha = -expm1(-tau)
//   C = c0 alpha + dc (int T du - T1),  int T du - T1 = T1 sum_i w_i expm1(tau - d_i)
// written so that every float quantity is accurate in absolute terms (the image's error is
// the transmittance-weighted sum of the segments' absolute errors): -ln b from the opacity
// a = 1 - b where b is near 1 (no cancellation in 1 - b), from b itself elsewhere; the
// differences across the segment from the difference of the piece coordinates (exact in
// double), never from two rounded end values. Where every lane's piece has constant
// opacity (db == 0) tau is kappa times the piece's -ln b0 (computed once in double) and
// int T du - T1 has a closed form (a series in tau): no log or exp but alpha's. Lanes with tau > 1 (several Gauss parts in
// the scalar rule), with 1 - a varying by more than a factor 2 (the scalar rule splits
// them) or non-finite inputs are left to the scalar Integrate (returned mask).
// tests/transfer_function_test.cpp checks it against the adaptive quadrature (1e-5) and
// against Integrate.
#pragma once

#include <cstdint>

#include "render/transfer_function.h"

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"  // the helpers are always inlined: no ABI crossing
#endif

namespace xmpvo {
namespace simd {

typedef float F8 __attribute__((vector_size(32)));
typedef int32_t I8 __attribute__((vector_size(32)));
typedef float F4 __attribute__((vector_size(16)));
typedef double D4 __attribute__((vector_size(32)));
typedef int64_t L4 __attribute__((vector_size(32)));

#define XMPVO_INLINE inline __attribute__((always_inline))

XMPVO_INLINE F8 Splat(float x) { return F8{} + x; }
XMPVO_INLINE F8 Select(I8 m, F8 a, F8 b) { return m ? a : b; }
XMPVO_INLINE F8 Min(F8 a, F8 b) { return a < b ? a : b; }
XMPVO_INLINE F8 Max(F8 a, F8 b) { return a > b ? a : b; }
// Lane mask as bits (bit l: lane l).
XMPVO_INLINE uint32_t Bits(I8 m) {
  const I8 b = m & I8{1, 2, 4, 8, 16, 32, 64, 128};
  return uint32_t(b[0] | b[1] | b[2] | b[3] | b[4] | b[5] | b[6] | b[7]);
}

// ln(b) for b in [1e-7, 2], with a = 1 - b known accurately (used where b is near 1):
// b = m 2^e, m in [sqrt(1/2), sqrt(2)), ln b = e ln 2 + 2 atanh(f / (2 + f)), f = m - 1
// (exact), or f = -a when e == 0. Error ~2 ulp of max(|ln b|, |a|).
XMPVO_INLINE F8 LogWithComplement(F8 b, F8 a) {
  I8 bits = (I8)b;
  I8 e = ((bits >> 23) & 0xff) - 127;
  F8 m = (F8)((bits & 0x007fffff) | 0x3f800000);  // [1, 2)
  const I8 big = m > Splat(1.41421356f);
  m = Select(big, m * 0.5f, m);
  e = e + (big & 1);
  F8 f = m - 1.0f;
  f = Select(e == 0, -a, f);
  const F8 s = f / (2.0f + f), s2 = s * s;
  // 2 atanh(s) = 2s (1 + s^2/3 + s^4/5 + ...), |s| <= 0.172: next term < 1e-9 relative.
  const F8 p = 1.0f + s2 * (1.0f / 3 + s2 * (1.0f / 5 + s2 * (1.0f / 7 + s2 * (1.0f / 9))));
  const F8 ef = __builtin_convertvector(e, F8);
  return ef * 0.693145752f + (ef * 1.42860682e-6f + 2.0f * s * p);
}

// expm1(x) for x in [-80, 80], accurate relative to the result: x = n ln 2 + r,
// |r| <= ln2 / 2, expm1(x) = 2^n expm1(r) + (2^n - 1).
XMPVO_INLINE F8 Expm1(F8 x) {
  x = Min(Max(x, Splat(-80.0f)), Splat(80.0f));
  const F8 n = __builtin_convertvector(__builtin_convertvector(x * 1.44269504f + (x < 0 ? -0.5f : 0.5f), I8), F8);
  const F8 r = (x - n * 0.693145752f) - n * 1.42860682e-6f;
  // Taylor to r^8 / 8!: the rest is < 3e-9 of r.
  const F8 p =
      r + r * r * (0.5f + r * (1.0f / 6 + r * (1.0f / 24 + r * (1.0f / 120 + r * (1.0f / 720 + r * (1.0f / 5040 + r * (1.0f / 40320)))))));
  const I8 ni = __builtin_convertvector(n, I8);
  const F8 two_n = (F8)((ni + 127) << 23);
  return two_n * p + (two_n - 1.0f);
}

// int_0^1 -ln(b0 + (b1 - b0) u) du for b1 / b0 in [1/2, 2], given b0, its complement a0,
// db = b1 - b0 (accurate) : MeanNegLog of transfer_function.cpp, its series branch always
// (|r| <= 1/3: the series to r^14 leaves < 1e-8 relative).
XMPVO_INLINE F8 MeanNegLog(F8 b0, F8 a0, F8 db) {
  const F8 m = b0 + 0.5f * db, am = a0 - 0.5f * db;
  const F8 r = db / (2.0f * b0 + db), r2 = r * r;
  const F8 series =
      r2 * (1.0f / 6 + r2 * (1.0f / 20 + r2 * (1.0f / 42 + r2 * (1.0f / 72 + r2 * (1.0f / 110 + r2 * (1.0f / 156 + r2 * (1.0f / 210)))))));
  return series - LogWithComplement(m, am);
}

#undef XMPVO_INLINE

}  // namespace simd

// The pieces of 8 lanes, struct of arrays (PieceLanes::Fill).
struct PieceLanes {
  alignas(32) double x0[8], inv_dx[8];
  alignas(32) float b0[8], a0[8], db[8], nl0[8], c0[3][8], dc[3][8];
  float inv_unit = 1;
  bool constant_colour = true;
  // Lane l in *piece[l]; lanes whose pointer is null get piece[0]'s values (or zeros).
  // Each field is built as a whole vector in registers and stored at once: 8 scalar
  // stores read back as one vector cannot be store-forwarded (a stall per field).
  __attribute__((always_inline)) void Fill(const TfPiece* const* piece) {
    const TfPiece* p[8];
    constant_colour = true;
    for (int l = 0; l < 8; ++l) {
      p[l] = piece[l] ? piece[l] : piece[0];
      constant_colour = constant_colour && p[l]->constant_colour;
    }
    inv_unit = p[7]->inv_unit;
#define XMPVO_F8(to, f)                                                                   \
  do {                                                                                     \
    const simd::F8 v = {p[0]->f, p[1]->f, p[2]->f, p[3]->f, p[4]->f, p[5]->f, p[6]->f, p[7]->f}; \
    __builtin_memcpy(to, &v, sizeof v);                                                    \
  } while (0)
#define XMPVO_D8(to, f)                                                                   \
  do {                                                                                     \
    const simd::D4 lo = {p[0]->f, p[1]->f, p[2]->f, p[3]->f}, hi = {p[4]->f, p[5]->f, p[6]->f, p[7]->f}; \
    __builtin_memcpy(to, &lo, sizeof lo);                                                  \
    __builtin_memcpy(to + 4, &hi, sizeof hi);                                              \
  } while (0)
    XMPVO_D8(x0, x0);
    XMPVO_D8(inv_dx, inv_dx);
    XMPVO_F8(b0, b0);
    XMPVO_F8(a0, a0);
    XMPVO_F8(db, db);
    XMPVO_F8(nl0, neg_log_b0);
    for (int k = 0; k < 3; ++k) {
      XMPVO_F8(c0[k], c0[k]);
      XMPVO_F8(dc[k], dc[k]);
    }
#undef XMPVO_F8
#undef XMPVO_D8
  }
  __attribute__((always_inline)) void Fill(const TfPiece& p) {
    // Broadcasts: whole-vector stores rather than 8 scalar ones per field.
    auto f8 = [](float* to, float v) __attribute__((always_inline)) {
      const simd::F8 x = simd::F8{} + v;
      __builtin_memcpy(to, &x, sizeof x);
    };
    auto d4 = [](double* to, double v) __attribute__((always_inline)) {
      const simd::D4 x = simd::D4{} + v;
      __builtin_memcpy(to, &x, sizeof x);
      __builtin_memcpy(to + 4, &x, sizeof x);
    };
    d4(x0, p.x0), d4(inv_dx, p.inv_dx);
    f8(b0, p.b0), f8(a0, p.a0), f8(db, p.db), f8(nl0, p.neg_log_b0);
    for (int k = 0; k < 3; ++k) f8(c0[k], p.c0[k]), f8(dc[k], p.dc[k]);
    constant_colour = p.constant_colour;
    inv_unit = p.inv_unit;
  }
};

// The 8 segments (scalar at the front and back end, length in mesh units) of lanes in
// `lanes` (bit l: lane l), lane l inside its piece of `pieces`: their premultiplied colour
// and opacity go to rgba[channel][lane]. Returns the lanes it left to the scalar
// TransferFunction::Integrate (optical depth > 1, or a non-finite input). Lanes outside
// `lanes` come out as zero.
__attribute__((always_inline)) inline uint32_t SegmentIntegral8(const PieceLanes& pl,
                                                               const float* s_front,
                                                               const float* s_back,
                                                               const float* length,
                                                               uint32_t lanes,
                                                               float rgba[4][8]) {
  using namespace simd;
  // The piece coordinate of both ends in double (4 lanes at a time: 8-lane doubles would be
  // split element-wise), rounded once to float; dw is their difference, exact in double.
  alignas(32) float w0f[8], dwf[8];
  F8 len;
  __builtin_memcpy(&len, length, sizeof len);
  const I8 active = ((I8{} + int32_t(lanes)) & I8{1, 2, 4, 8, 16, 32, 64, 128}) != 0;
  for (int h = 0; h < 8; h += 4) {
    F4 f4, b4;
    D4 x0, inv;
    __builtin_memcpy(&f4, s_front + h, sizeof f4);
    __builtin_memcpy(&b4, s_back + h, sizeof b4);
    __builtin_memcpy(&x0, pl.x0 + h, sizeof x0);
    __builtin_memcpy(&inv, pl.inv_dx + h, sizeof inv);
    const D4 sf = __builtin_convertvector(f4, D4), sb = __builtin_convertvector(b4, D4);
    D4 w0 = (sf - x0) * inv, w1 = (sb - x0) * inv;
    w0 = w0 < 0 ? D4{} : w0 > 1 ? D4{} + 1 : w0;
    w1 = w1 < 0 ? D4{} : w1 > 1 ? D4{} + 1 : w1;
    const F4 a = __builtin_convertvector(w0, F4), d = __builtin_convertvector(w1 - w0, F4);
    __builtin_memcpy(&w0f[h], &a, sizeof a);
    __builtin_memcpy(&dwf[h], &d, sizeof d);
  }
  F8 fw0, dw, pb0, pa0, pdb;
  __builtin_memcpy(&fw0, w0f, sizeof fw0);
  __builtin_memcpy(&dw, dwf, sizeof dw);
  __builtin_memcpy(&pb0, pl.b0, sizeof pb0);
  __builtin_memcpy(&pa0, pl.a0, sizeof pa0);
  __builtin_memcpy(&pdb, pl.db, sizeof pdb);
  const F8 b0 = pb0 + fw0 * pdb, a0 = pa0 - fw0 * pdb;
  const F8 db = dw * pdb;
  const F8 kappa = len * pl.inv_unit;
  // Lanes whose piece has constant opacity (db == 0; inactive lanes do not count): the
  // extinction is the piece's, -ln b0 computed once in double (no log here).
  const bool flat = Bits(active & (pdb != 0.0f)) == 0;
  F8 nl0;
  __builtin_memcpy(&nl0, pl.nl0, sizeof nl0);
  const F8 tau = kappa * (flat ? nl0 : MeanNegLog(b0, a0, db));
  // Lanes for the scalar rule: several parts (tau > 1), 1 - a varying by more than a
  // factor 2 (the renderer splits those first; the slack covers its float cuts), NaN or
  // infinite inputs.
  const F8 b1 = b0 + db;
  const I8 finite = (tau == tau) & (tau <= 1.0f) & (kappa > 0.0f) &
                    (Max(b0, b1) <= 2.001f * Min(b0, b1));
  const I8 scalar = active & ~finite;
  const I8 done = active & finite;
  const F8 alpha = -Expm1(-tau);
  // The colour slopes are loaded where used, not copied to a local array: GCC copied it
  // in 16-byte halves and read it back as 32 bytes, which cannot be store-forwarded.
  auto dc = [&pl](int k) __attribute__((always_inline)) {
    F8 v;
    __builtin_memcpy(&v, pl.dc[k], sizeof v);
    return v;
  };
  F8 col[3];
  for (int k = 0; k < 3; ++k) {
    F8 c0;
    __builtin_memcpy(&c0, pl.c0[k], sizeof c0);
    col[k] = (c0 + fw0 * dc(k)) * alpha;
  }
  if (!pl.constant_colour && flat) {
    // Constant extinction: T(u) = exp(-tau u), so int_0^1 T du - T(1) =
    // (1 - e^-tau) / tau - e^-tau = sum_{k>=1} (-1)^(k+1) k tau^k / (k+1)!, summed to k = 12
    // (tau <= 1 here: the rest is < 2e-9; no cancellation, no log or exp).
    const F8 m =
        tau * (1.0f / 2 + tau * (-1.0f / 3 + tau * (1.0f / 8 + tau * (-1.0f / 30 + tau * (1.0f / 144 + tau * (-1.0f / 840 + tau * (1.0f / 5760 + tau * (-1.0f / 45360 + tau * (1.0f / 403200 + tau * (-1.0f / 3991680 + tau * (1.0f / 43545600 + tau * (-1.0f / 518918400))))))))))));
    for (int k = 0; k < 3; ++k) col[k] += (dw * dc(k)) * m;
  } else if (!pl.constant_colour) {
    // int_0^1 T du - T(1) = T(1) sum_i w_i expm1(tau - d_i), d_i the depth at node u_i.
    constexpr float kX[4] = {0.069431844202973712f, 0.33000947820757187f,
                             0.66999052179242813f, 0.93056815579702629f};
    constexpr float kW[4] = {0.17392742256872693f, 0.32607257743127307f,
                             0.32607257743127307f, 0.17392742256872693f};
    F8 sum = F8{};
    for (int i = 0; i < 4; ++i) {
      const F8 d = (kappa * kX[i]) * MeanNegLog(b0, a0, db * kX[i]);
      sum += kW[i] * Expm1(tau - d);
    }
    const F8 m = (1.0f - alpha) * sum;
    for (int k = 0; k < 3; ++k) col[k] += (dw * dc(k)) * m;
  }
  for (int k = 0; k < 3; ++k) col[k] = Select(done, col[k], F8{});
  const F8 a = Select(done, alpha, F8{});
  for (int k = 0; k < 3; ++k) __builtin_memcpy(rgba[k], &col[k], sizeof col[k]);
  __builtin_memcpy(rgba[3], &a, sizeof a);
  return Bits(scalar);
}

// One piece for all lanes.
__attribute__((always_inline)) inline uint32_t SegmentIntegral8(const TfPiece& piece,
                                                               const float* s_front,
                                                               const float* s_back,
                                                               const float* length,
                                                               uint32_t lanes,
                                                               float rgba[4][8]) {
  PieceLanes pl;
  pl.Fill(piece);
  return SegmentIntegral8(pl, s_front, s_back, length, lanes, rgba);
}

// SegmentIntegral8 compiled as a function (AVX2 or baseline clone), for tests and benches.
uint32_t SegmentIntegral8Call(const TfPiece& piece, const float* s_front, const float* s_back,
                              const float* length, uint32_t lanes, float rgba[4][8]);

}  // namespace xmpvo

#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif
