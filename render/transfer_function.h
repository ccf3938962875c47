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
// of `kTableSize` nodes spanning the range (exact for the table's linear interpolant).
#pragma once

#include <array>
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
// Errors name `source` and the JSON path of the bad value (e.g. "points[2].rgba: ...").
Result<TransferFunctionSpec> ParseTransferFunction(const std::string& json_text,
                                                   const std::string& source);
Result<TransferFunctionSpec> LoadTransferFunction(const std::string& path);

// Premultiplied RGBA of one segment (alpha = 1 - exp(-tau)).
using Rgba = std::array<float, 4>;

class TransferFunction {
 public:
  static constexpr int kTableSize = 1024;
  // Resolves `spec` for a field whose values span [field_lo, field_hi] on a mesh with
  // bounding-box diagonal `diagonal`. Fails on an empty range with relative points.
  static Result<TransferFunction> Create(const TransferFunctionSpec& spec, double field_lo,
                                         double field_hi, double diagonal);

  // The segment's premultiplied colour and opacity (see the quadrature above).
  Rgba Integrate(float s_front, float s_back, float length) const;

  double lo() const { return lo_; }
  double hi() const { return hi_; }
  double unit_length() const { return unit_length_; }

 private:
  double lo_ = 0, hi_ = 1, unit_length_ = 1;
  float inv_step_ = 1;
  // Per node: sigma, sigma*r, sigma*g, sigma*b, and their prefix integrals.
  std::vector<std::array<float, 4>> value_, prefix_;
};

}  // namespace xmpvo
