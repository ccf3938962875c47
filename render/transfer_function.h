// SPDX-License-Identifier: Apache-2.0
// TransferFunction: maps a scalar to emitted colour and extinction for emission-absorption
// volume rendering (Evaluate), and integrates one ray segment exactly (Integrate, the
// splat's). The reference ray caster uses only Evaluate, so the two stay independent.
//
// Control points (s, r, g, b, a) are piecewise linear in s; s is relative to the scalar
// range by default (0 = range.lo, 1 = range.hi). `a` is the opacity of a slab of
// thickness `unit_length` of constant scalar, so the extinction coefficient is
// sigma(s) = -ln(1 - a(s)) / unit_length (a clamped to [0, 1 - 1e-6]); the colour (r,g,b)
// is the emitted colour, not premultiplied. Outside the range the end points hold.
//
// Segment integral (exact for this model): along a segment of length L whose scalar goes
// linearly from s_front to s_back, with c the colour, sigma the extinction and
// T(t) = exp(-int_0^t sigma) the transmittance from the segment's front,
//   alpha = 1 - T(L),   C = int_0^L c(t) sigma(t) T(t) dt   (premultiplied colour).
// The segment is split where it crosses a control point (b(u) = 1 - a is then linear in
// each part) and, in a part where b varies by more than a factor 2 between its own ends,
// where b halves from the part's larger end (so a part that crosses such a level with b
// within a factor 2 is not split: the condition belongs to the part, not to the piece of
// the model). Per part (u in [0, 1]):
//   tau = (l / unit_length) * int_0^1 -ln b(u) du        closed form (series when b varies
//                                                          by under 1/8, no cancellation),
//   C   = c0 (1 - T1) + (c1 - c0) (int_0^1 T(u) du - T1)  integration by parts, c linear,
// and int T du by 4-node Gauss-Legendre on parts of optical depth <= 1 with T(u) from the
// closed form. The factor-2 bound keeps ln b's singularity at least one part length away,
// so the rule converges geometrically: tests/transfer_function_test.cpp checks every
// channel within 1e-6 of an independent adaptive quadrature, optical depths 0 to 70,
// control points 1e-3 apart, both directions, s_front == s_back. Pieces front to back
// composite exactly (C += T_acc C_piece); once T_acc < 1e-9 the rest is dropped.
// Cost: no allocation; a loop over pieces and over parts (data-dependent trip counts, but
// the same straight-line body per part: 4 independent log/exp node evaluations, one SIMD
// vector of doubles); typically one piece of one part, ~10 log/exp in all. xmpvo_tf_bench
// times it per kind of segment.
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

// One linear piece of the model (between two control points), for SegmentIntegral8 (render/segment_integral.h;
// TransferFunction::PieceOn makes it): with w = (s - x0) * inv_dx clamped to [0, 1],
// 1 - a = b0 + w db and the colour is c0 + w dc; inv_dx = 0 beyond the end points (the
// model is constant there).
struct TfPiece {
  double x0 = 0, inv_dx = 0;
  float b0 = 1, a0 = 0, db = 0;  // a0 = 1 - b0, computed in double (accurate where b0 ~ 1)
  float c0[3] = {0, 0, 0}, dc[3] = {0, 0, 0};
  float inv_unit = 1;  // 1 / unit_length
  float max_neg_log = 0;  // max of -ln(1 - a) over the piece: depth <= this * length / unit
  float neg_log_b0 = 0;   // -ln b0, computed in double: the extinction where db == 0
  bool constant_colour = true;
};

// Where a part whose 1 - a goes linearly from b0 to b1 (both in (0, 1]) is split so that
// 1 - a varies by at most a factor 2 in each sub-part, as the integral's Gauss rule needs:
// at the levels hi / 2^k > lo from the larger end, k >= 1. Front to back, cut j is at
// fraction v[j] of the part (exactly (b[j] - b0) / (b1 - b0)) with 1 - a = b[j] there;
// their number (0 when the part needs none; at most kMaxHalvingCuts).
inline constexpr int kMaxHalvingCuts = 32;  // 1 - a >= 1e-6 (the model's bound) needs 20
inline int HalvingCuts(double b0, double b1, double* v, double* b) {
  const double hi = b0 > b1 ? b0 : b1, lo = b0 > b1 ? b1 : b0;
  double cut[kMaxHalvingCuts];
  int n = 0;
  for (double x = hi / 2; x > lo && n < kMaxHalvingCuts; x /= 2) cut[n++] = x;
  for (int j = 0; j < n; ++j) {
    b[j] = cut[b1 < b0 ? j : n - 1 - j];
    v[j] = (b[j] - b0) / (b1 - b0);
  }
  return n;
}

// The transfer function at one scalar value: emitted colour and extinction (per mesh unit).
struct TfSample {
  double rgb[3];
  double sigma;
};

class TransferFunction {
 public:
  // Resolves `spec` for a field whose values span [field_lo, field_hi] on a mesh with
  // bounding-box diagonal `diagonal`. Fails on an empty range with relative points, and on
  // a spec that ParseTransferFunction would reject.
  static Result<TransferFunction> Create(const TransferFunctionSpec& spec, double field_lo,
                                         double field_hi, double diagonal);

  // The segment's premultiplied colour and opacity (see the integral above); `length` in
  // mesh units. Zero for length <= 0 or where sigma is 0 all along; NaN scalars count as
  // below the range.
  Rgba Integrate(float s_front, float s_back, float length) const;

  // The model at scalar `s` (field units): rgb and opacity linear between control points,
  // the end points held outside, sigma = -ln(1 - a) / unit_length. For renderers that
  // integrate on their own (the reference ray caster).
  TfSample Evaluate(double s) const;
  // The control points' scalars (field units), increasing: Evaluate is linear in s between
  // consecutive ones, so a renderer integrating on its own cuts its segments there (a
  // quadrature that samples across a narrow opacity peak can step over it unseen).
  std::vector<double> ControlScalars() const;

  // True when the opacity is exactly 0 at every scalar in [lo, hi] (so a cell whose scalar
  // stays there adds nothing to any ray); false for NaN bounds. Exact: the opacity is
  // piecewise linear, so it is 0 on [lo, hi] iff it is 0 at the control points of every
  // piece that [lo, hi] reaches into (and at lo and hi when they fall inside a piece).
  bool ZeroOpacityOn(double lo, double hi) const;

  // The piece of the model (see Integrate) that holds all of [lo, hi], if one does
  // (false for NaN bounds or a range crossing a control point): segments whose scalar stays in
  // [lo, hi] can then go to SegmentIntegral8.
  bool PieceOn(double lo, double hi, TfPiece* piece) const;

  // The pieces that [lo, hi] spans, in increasing s, and the breakpoints between them
  // (breaks[i] ends pieces[i]): their number, or 0 when there are more than `max` (or for
  // NaN bounds).
  int PiecesOn(double lo, double hi, TfPiece* pieces, double* breaks, int max) const;

  // The resolved range (relative s = 0 and 1), in field units.
  double lo() const { return lo_; }
  double hi() const { return hi_; }
  double unit_length() const { return unit_length_; }

 private:
  // Breakpoint j: scalar (field units), 1 - opacity, colour. Piece j is [x_j, x_{j+1}];
  // below x_0 and above the last the end points hold.
  struct Node {
    double x, b, rgb[3];
    double neg_log = 0;  // -ln b (nodes_ only)
  };
  // The piece between nodes p and p + 1 (p = -1: below the first; the last node: above).
  void FillPiece(int p, TfPiece* piece) const;
  double lo_ = 0, hi_ = 1, unit_length_ = 1;
  std::vector<Node> nodes_;  // the control points, s strictly increasing
};

}  // namespace xmpvo
