// TransferFunction: maps a scalar to emitted colour and extinction for emission-absorption
// volume rendering, and integrates one ray segment. Shared by the splat compositor and
// the reference ray caster, so with the same segments both produce the same pixels.
//
// Control points (s, r, g, b, a) are piecewise linear in s; s is relative to the scalar
// range by default (0 = range.lo, 1 = range.hi). `a` is the opacity of a slab of
// thickness `unit_length` of constant scalar, so the extinction coefficient is
// sigma(s) = -ln(1 - a(s)) / unit_length (a clamped to [0, 1 - 1e-6]); the colour (r,g,b)
// is the emitted colour, not premultiplied. Outside the range the end points hold.
//
// Quadrature (stated, identical in both renderers): along a segment of length L whose
// scalar goes linearly from s_front to s_back, the optical depth is exact,
//   tau = L * mean(sigma over [s_front, s_back]),
// and the emitted colour is the sigma-weighted mean colour over the segment,
//   C = (1 - exp(-tau)) * mean(sigma * c) / mean(sigma),
// which is exact when the colour is constant along the segment (and for any segment of
// constant scalar). Means come from prefix integrals of sigma and sigma * c over a table
// of `kTableSize` nodes spanning the control points (exact for the table's linear
// interpolant; the prefix sums are doubles, and a segment within one table step is
// integrated directly, so short segments and s_front == s_back suffer no cancellation).
// Outside the control points the end points hold, so the integrals extend linearly.
// Cost: no allocation, at most one expm1 (optically thin segments, tau < 1/16, use a
// 6th-order series instead), two table lookups; ~20 ns per call on the 2-core VM.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "engine/util/status.h"

namespace xmpvo {

struct TfPoint {
  double s = 0;                 // position (relative or absolute, see TransferFunctionSpec)
  std::array<float, 4> rgba{};  // emitted colour and slab opacity, each in [0, 1]
};

// What a user writes (JSON, see ParseTransferFunction); resolved against a field's range.
struct TransferFunctionSpec {
  std::vector<TfPoint> points;                 // at least 2, s strictly increasing
  bool absolute = false;                       // s in field units instead of [0, 1] of the range
  std::optional<std::array<double, 2>> range;  // default: the field's min and max
  std::optional<double> unit_length;           // default: the mesh's bounding-box diagonal / 50
};

// A sensible default: a blue -> cyan -> yellow -> red ramp with opacity rising with s.
TransferFunctionSpec DefaultTransferFunction();

// Parses a transfer function from JSON text. Format:
//   {"points": [[s, r, g, b, a], ...] or [{"s": S, "rgba": [r, g, b, a]}, ...],
//    "absolute": false, "range": [lo, hi], "unit_length": L}
// Errors name `source` and the JSON path of the bad value (e.g. "points[2].rgba[3]: ...").
// Rejected: unknown keys, fewer than 2 points, s not strictly increasing, rgba outside
// [0, 1], a range that is not [lo, hi] with lo < hi (or given with "absolute": true, where
// it would mean nothing), a unit_length that is not a positive number.
Result<TransferFunctionSpec> ParseTransferFunction(const std::string& json_text,
                                                   const std::string& source);
Result<TransferFunctionSpec> LoadTransferFunction(const std::string& path);

// Premultiplied RGBA of one segment (alpha = 1 - exp(-tau)).
using Rgba = std::array<float, 4>;

class TransferFunction {
 public:
  static constexpr int kTableSize = 1024;
  // Resolves `spec` for a field whose values span [field_lo, field_hi] on a mesh with
  // bounding-box diagonal `diagonal`. Fails on an empty range with relative points, and on
  // a spec that ParseTransferFunction would reject.
  static Result<TransferFunction> Create(const TransferFunctionSpec& spec, double field_lo,
                                         double field_hi, double diagonal);

  // The segment's premultiplied colour and opacity (see the quadrature above); `length`
  // in mesh units. Zero for length <= 0 or where sigma is 0 all along. Inline: it runs once
  // per fragment (~50M times per 1280x720 frame of a 1M-cell mesh).
  Rgba Integrate(float s_front, float s_back, float length) const;

  // The resolved range (relative s = 0 and 1), in field units.
  double lo() const { return lo_; }
  double hi() const { return hi_; }
  double unit_length() const { return unit_length_; }

 private:
  // Integrals over [a, b], a <= b, in table units (node i at u = i) of sigma and sigma * c,
  // into `sum`; returns w such that the means are sum / w (w = 1 where sum holds the means).
  float Sums(float a, float b, float sum[4]) const;

  double lo_ = 0, hi_ = 1, unit_length_ = 1;
  double table_lo_ = 0, inv_step_ = 1;
  float table_lo_f_ = 0, inv_step_f_ = 1;  // u = (s - table_lo_f_) * inv_step_f_
  // Per node: sigma, sigma*r, sigma*g, sigma*b; the slope to the next node (0 at the last);
  // the exact integral of the interpolant from node 0 (in table units).
  std::vector<std::array<float, 4>> value_, slope_;
  std::vector<std::array<double, 4>> prefix_;
};

inline float TransferFunction::Sums(float a, float b, float sum[4]) const {
  constexpr int m = kTableSize - 1;  // last node
  const float* v0 = value_[0].data();
  const float* vm = value_[m].data();
  if (b <= 0) {
    for (int c = 0; c < 4; ++c) sum[c] = v0[c];
    return 1;
  }
  if (a >= m) {
    for (int c = 0; c < 4; ++c) sum[c] = vm[c];
    return 1;
  }
  const float a_in = a > 0 ? a : 0.0f, b_in = b < m ? b : float(m);
  const int ia = std::min(int(a_in), m - 1), ib = std::min(int(b_in), m - 1);
  const float fa = a_in - float(ia), fb = b_in - float(ib);
  const float* va = value_[ia].data();
  const float* sa = slope_[ia].data();
  if (ia == ib && a >= 0 && b <= m) {
    // Within one table step: the interpolant's mean directly, no cancellation.
    const float h = 0.5f * (fa + fb);
    for (int c = 0; c < 4; ++c) sum[c] = va[c] + h * sa[c];
    return 1;
  }
  // Here a < b: the pieces below node 0, inside the table and above the last node.
  const float below = a_in - a, above = b - b_in;
  if (ia == ib) {
    const float h = 0.5f * (fa + fb), w = b_in - a_in;
    for (int c = 0; c < 4; ++c) sum[c] = w * (va[c] + h * sa[c]);
  } else {
    const float* vb = value_[ib].data();
    const float* sb = slope_[ib].data();
    const double* pa = prefix_[ia + 1].data();
    const double* pb = prefix_[ib].data();
    const float wa = 1 - fa, ha = 0.5f * (fa + 1), hb = 0.5f * fb;
    for (int c = 0; c < 4; ++c)
      sum[c] = wa * (va[c] + ha * sa[c]) + float(pb[c] - pa[c]) + fb * (vb[c] + hb * sb[c]);
  }
  for (int c = 0; c < 4; ++c) sum[c] += below * v0[c] + above * vm[c];
  return b - a;
}

inline Rgba TransferFunction::Integrate(float s_front, float s_back, float length) const {
  // Table units; NaN and huge values pinned far outside the table, where the ends hold.
  constexpr float kFar = 1e30f;
  float a = (s_front - table_lo_f_) * inv_step_f_;
  float b = (s_back - table_lo_f_) * inv_step_f_;
  a = a >= -kFar ? (a <= kFar ? a : kFar) : -kFar;
  b = b >= -kFar ? (b <= kFar ? b : kFar) : -kFar;
  // The means do not depend on the direction (min/max: no unpredictable branch).
  float sum[4];
  const double w = Sums(std::min(a, b), std::max(a, b), sum);  // means: sum / w
  if (!(sum[0] > 0) || !(length > 0)) return {0, 0, 0, 0};
  // One division for both 1 / w and 1 / mean(sigma).
  const double r = 1.0 / (w * sum[0]);
  const double tau = double(length) * sum[0] * sum[0] * r;
  // 1 - exp(-tau): most segments are optically thin, where a short series is exact to
  // rounding (remainder < tau^7 / 5040 < 1e-12) and cheaper than expm1; Estrin's scheme
  // keeps its dependency chain short.
  double alpha;
  if (tau < 0.0625) {
    const double t2 = tau * tau;
    alpha = tau * ((1 - tau * (1.0 / 2)) +
                   t2 * ((1.0 / 6 - tau * (1.0 / 24)) + t2 * (1.0 / 120 - tau * (1.0 / 720))));
  } else {
    alpha = -std::expm1(-tau);
  }
  const double k = alpha * w * r;  // alpha / mean(sigma)
  return {float(k * sum[1]), float(k * sum[2]), float(k * sum[3]), float(alpha)};
}

}  // namespace xmpvo
