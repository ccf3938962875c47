// SPDX-License-Identifier: Apache-2.0
#include "render/transfer_function.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string_view>

#include <nlohmann/json.hpp>

#include "engine/io/file_bytes.h"
#include "engine/io/json_limits.h"
#include "engine/io/text_scanner.h"
#include "render/colormap.h"

namespace xmpvo {

namespace {

using Json = nlohmann::json;

constexpr double kMaxOpacity = 1 - 1e-6;  // keeps sigma finite

std::string Describe(const Json& j) {
  std::string d = j.dump();
  if (d.size() > 40) d = d.substr(0, 37) + "...";
  return d;
}

// A number at `path`, or an error naming it.
Status GetNumber(const Json& j, const std::string& path, const std::string& source, double* out) {
  if (!j.is_number())
    return Status::Error(source + ": " + path + ": expected a number, got " + Describe(j));
  *out = j.get<double>();
  if (!std::isfinite(*out))
    return Status::Error(source + ": " + path + ": " + Describe(j) + " is not a finite number");
  return Status::Ok();
}

Status GetUnit(const Json& j, const std::string& path, const std::string& source, const char* what,
               float* out) {
  double x;
  if (Status st = GetNumber(j, path, source, &x); !st.ok()) return st;
  if (x < 0 || x > 1)
    return Status::Error(source + ": " + path + ": " + what + " " + Describe(j) +
                         " is outside [0, 1]");
  *out = static_cast<float>(x);
  return Status::Ok();
}

constexpr const char* kChannel[4] = {"red", "green", "blue", "opacity"};

Status ParsePoint(const Json& p, const std::string& path, const std::string& source, TfPoint* out) {
  if (p.is_array()) {
    if (p.size() != 5)
      return Status::Error(source + ": " + path + ": expected [s, r, g, b, a] (5 numbers), got " +
                           std::to_string(p.size()) + " values");
    if (Status st = GetNumber(p[0], path + "[0]", source, &out->s); !st.ok()) return st;
    for (int c = 0; c < 4; ++c)
      if (Status st = GetUnit(p[c + 1], path + "[" + std::to_string(c + 1) + "]", source,
                              kChannel[c], &out->rgba[c]);
          !st.ok())
        return st;
    return Status::Ok();
  }
  if (!p.is_object())
    return Status::Error(source + ": " + path +
                         ": expected [s, r, g, b, a] or {\"s\": S, \"rgba\": [r, g, b, a]}, got " +
                         Describe(p));
  for (auto it = p.begin(); it != p.end(); ++it)
    if (it.key() != "s" && it.key() != "rgba")
      return Status::Error(source + ": " + path + "." + it.key() +
                           ": unknown key (a point has \"s\" and \"rgba\")");
  if (!p.contains("s") || !p.contains("rgba"))
    return Status::Error(source + ": " + path + ": a point needs both \"s\" and \"rgba\"");
  if (Status st = GetNumber(p["s"], path + ".s", source, &out->s); !st.ok()) return st;
  const Json& rgba = p["rgba"];
  if (!rgba.is_array() || rgba.size() != 4)
    return Status::Error(source + ": " + path + ".rgba: expected [r, g, b, a] (4 numbers), got " +
                         Describe(rgba));
  for (int c = 0; c < 4; ++c)
    if (Status st = GetUnit(rgba[c], path + ".rgba[" + std::to_string(c) + "]", source, kChannel[c],
                            &out->rgba[c]);
        !st.ok())
      return st;
  return Status::Ok();
}

// The checks a spec needs however it was made (parsed or built in code).
Status CheckSpec(const TransferFunctionSpec& spec, const std::string& source) {
  if (spec.points.size() < 2)
    return Status::Error(source + ": points: " + std::to_string(spec.points.size()) +
                         " control point(s); a transfer function needs at least 2");
  for (size_t i = 0; i < spec.points.size(); ++i) {
    const TfPoint& p = spec.points[i];
    const std::string path = "points[" + std::to_string(i) + "]";
    if (!std::isfinite(p.s)) return Status::Error(source + ": " + path + ": s is not finite");
    if (i > 0 && !(p.s > spec.points[i - 1].s))
      return Status::Error(source + ": " + path + ": s = " + Describe(Json(p.s)) +
                           " is not greater than the previous point's " +
                           Describe(Json(spec.points[i - 1].s)) + " (s must increase strictly)");
    for (int c = 0; c < 4; ++c)
      if (!(p.rgba[c] >= 0 && p.rgba[c] <= 1))
        return Status::Error(source + ": " + path + ": " + kChannel[c] + " " +
                             Describe(Json(p.rgba[c])) + " is outside [0, 1]");
  }
  if (spec.range) {
    const auto& r = *spec.range;
    if (spec.absolute)
      return Status::Error(source +
                           ": range: with \"absolute\": true the points are field values "
                           "already; drop \"range\" or make the points relative");
    if (!std::isfinite(r[0]) || !std::isfinite(r[1]) || !(r[0] < r[1]))
      return Status::Error(source + ": range: expected [lo, hi] with lo < hi, got [" +
                           Describe(Json(r[0])) + ", " + Describe(Json(r[1])) + "]");
  }
  if (spec.unit_length && !(std::isfinite(*spec.unit_length) && *spec.unit_length > 0))
    return Status::Error(source + ": unit_length: " + Describe(Json(*spec.unit_length)) +
                         " is not a positive length");
  return Status::Ok();
}

}  // namespace

TransferFunctionSpec DefaultTransferFunction() {
  TransferFunctionSpec spec;
  spec.points = {{0.0, {0.10f, 0.20f, 0.90f, 0.02f}},
                 {0.33, {0.05f, 0.80f, 0.90f, 0.05f}},
                 {0.66, {1.00f, 0.90f, 0.10f, 0.12f}},
                 {1.0, {0.90f, 0.10f, 0.05f, 0.30f}}};
  return spec;
}

Result<TransferFunctionSpec> ParseTransferFunction(const std::string& json_text,
                                                   const std::string& source) {
  if (Status s = CheckJsonLimits(json_text, source); !s.ok()) return s;
  Json j;
  try {
    j = Json::parse(json_text);
  } catch (const Json::exception& e) {
    std::string what = e.what();
    if (const size_t at = what.find("] "); at != std::string::npos) what = what.substr(at + 2);
    return Status::Error(source + ": not valid JSON: " + what);
  }
  if (!j.is_object())
    return Status::Error(source + ": expected a JSON object {\"points\": [...], ...}, got " +
                         Describe(j));
  TransferFunctionSpec spec;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& key = it.key();
    const Json& v = it.value();
    if (key == "points") {
      if (!v.is_array())
        return Status::Error(source + ": points: expected an array of control points, got " +
                             Describe(v));
      for (size_t i = 0; i < v.size(); ++i) {
        TfPoint p;
        if (Status st = ParsePoint(v[i], "points[" + std::to_string(i) + "]", source, &p); !st.ok())
          return st;
        spec.points.push_back(p);
      }
    } else if (key == "absolute") {
      if (!v.is_boolean())
        return Status::Error(source + ": absolute: expected true or false, got " + Describe(v));
      spec.absolute = v.get<bool>();
    } else if (key == "range") {
      if (!v.is_array() || v.size() != 2)
        return Status::Error(source + ": range: expected [lo, hi], got " + Describe(v));
      std::array<double, 2> r;
      for (int k = 0; k < 2; ++k)
        if (Status st = GetNumber(v[k], "range[" + std::to_string(k) + "]", source, &r[k]);
            !st.ok())
          return st;
      spec.range = r;
    } else if (key == "unit_length") {
      double x;
      if (Status st = GetNumber(v, "unit_length", source, &x); !st.ok()) return st;
      spec.unit_length = x;
    } else if (key == "colormap" || key == "opacity") {
      // Read by ApplyTransferPresets below, once the other keys are known.
    } else {
      return Status::Error(source + ": " + Printable(key) +
                           ": unknown key (expected points, colormap, opacity, absolute, range, "
                           "unit_length)");
    }
  }
  if (j.contains("colormap") || j.contains("opacity")) {
    if (Status st = ApplyTransferPresets(j, source, &spec); !st.ok()) return st;
  } else if (!j.contains("points")) {
    return Status::Error(source +
                         ": points: missing (at least 2 control points [s, r, g, b, a], or "
                         "\"colormap\": NAME)");
  }
  if (Status st = CheckSpec(spec, source); !st.ok()) return st;
  return spec;
}

Result<TransferFunctionSpec> LoadTransferFunction(const std::string& path) {
  Result<std::string> text = ReadFileBytes(path);
  if (!text.ok()) return text.status();
  return ParseTransferFunction(text.value(), path);
}

Result<TransferFunction> TransferFunction::Create(const TransferFunctionSpec& spec, double field_lo,
                                                  double field_hi, double diagonal) {
  if (Status st = CheckSpec(spec, "transfer function"); !st.ok()) return st;
  TransferFunction tf;
  if (spec.absolute) {
    tf.lo_ = spec.points.front().s;
    tf.hi_ = spec.points.back().s;
  } else {
    tf.lo_ = spec.range ? (*spec.range)[0] : field_lo;
    tf.hi_ = spec.range ? (*spec.range)[1] : field_hi;
    if (!(std::isfinite(tf.lo_) && std::isfinite(tf.hi_) && tf.lo_ < tf.hi_))
      return Status::Error(
          "transfer function: the scalar's range [" + Describe(Json(tf.lo_)) + ", " +
          Describe(Json(tf.hi_)) +
          "] is empty, so relative control points mean nothing; give \"range\": [lo, hi] or "
          "\"absolute\": true, or pick another field");
  }
  tf.unit_length_ = spec.unit_length ? *spec.unit_length : (diagonal > 0 ? diagonal / 50 : 1.0);

  // Control points in field units.
  const size_t np = spec.points.size();
  for (size_t i = 0; i < np; ++i) {
    const TfPoint& p = spec.points[i];
    Node n;
    n.x = spec.absolute ? p.s : tf.lo_ + p.s * (tf.hi_ - tf.lo_);
    n.b = 1 - std::min(double(p.rgba[3]), kMaxOpacity);
    for (int c = 0; c < 3; ++c) n.rgb[c] = p.rgba[c];
    if (i > 0 && !(n.x > tf.nodes_.back().x))
      return Status::Error("transfer function: control points " + std::to_string(i - 1) + " and " +
                           std::to_string(i) +
                           " fall on the same scalar value once resolved against the range");
    tf.nodes_.push_back(n);
  }
  for (Node& n : tf.nodes_) n.neg_log = -std::log(n.b);  // once: PieceOn runs per cell
  return tf;
}

namespace {

// int_0^1 -ln(b0 + (b1 - b0) u) du, for b0, b1 > 0.
inline double MeanNegLog(double b0, double b1) {
  const double r = (b1 - b0) / (b1 + b0), r2 = r * r;
  if (r2 < 1.0 / 64) {
    // -ln m + sum_k r^2k / (2k (2k + 1)), m the mean; the next term is < 3e-16 of the first.
    return -std::log(0.5 * (b0 + b1)) +
           r2 * (1.0 / 6 +
                 r2 * (1.0 / 20 + r2 * (1.0 / 42 + r2 * (1.0 / 72 + r2 * (1.0 / 110 + r2 / 156)))));
  }
  return 1 - (b1 * std::log(b1) - b0 * std::log(b0)) / (b1 - b0);
}

// 4-node Gauss-Legendre on [0, 1].
constexpr double kGaussX[4] = {0.5 - 0.5 * 0.8611363115940526, 0.5 - 0.5 * 0.3399810435848563,
                               0.5 + 0.5 * 0.3399810435848563, 0.5 + 0.5 * 0.8611363115940526};
constexpr double kGaussW[4] = {0.5 * 0.3478548451374538, 0.5 * 0.6521451548625461,
                               0.5 * 0.6521451548625461, 0.5 * 0.3478548451374538};
// Optical depth beyond which the rest of a segment is dropped: exp(-20.8) < 1e-9.
constexpr double kOpaqueDepth = 20.8;

// One piece: 1 - a linear from b0 to b1 (within a factor 2), colour linear from c0 to c1,
// optical thickness kappa (length / unit_length). Returns alpha; `c` the premultiplied
// colour.
inline double IntegratePiece(double kappa, double b0, double b1, const double* c0, const double* c1,
                             double* c) {
  const double tau = kappa * MeanNegLog(b0, b1);
  const double alpha = -std::expm1(-tau);
  const double dc[3] = {c1[0] - c0[0], c1[1] - c0[1], c1[2] - c0[2]};
  for (int k = 0; k < 3; ++k) c[k] = c0[k] * alpha;
  if ((dc[0] == 0 && dc[1] == 0 && dc[2] == 0) || !(tau > 0)) return alpha;
  // int_0^1 T du - T(1), T(u) = exp(-kappa G(u)), G(u) = u MeanNegLog(b0, b(u)): Gauss-Legendre
  // on consecutive parts of optical depth <= 1 (halved until they are, then allowed to
  // double), until the piece ends or T is negligible.
  const double db = b1 - b0;
  auto depth = [&](double u) { return kappa * u * MeanNegLog(b0, b0 + u * db); };
  double m = 0, ua = 0, depth_a = 0, h = 1, depth_b = tau;
  while (ua < 1 && depth_a <= kOpaqueDepth) {
    h = std::min(1 - ua, 2 * h);
    if (!(ua == 0 && h == 1)) depth_b = depth(ua + h);
    while (depth_b - depth_a > 1) depth_b = depth(ua + (h *= 0.5));
    for (int i = 0; i < 4; ++i) {
      const double u = ua + h * kGaussX[i];
      m += h * kGaussW[i] * std::exp(-depth(u));
    }
    ua += h, depth_a = depth_b;
  }
  const double d = m - (1 - alpha);
  for (int k = 0; k < 3; ++k) c[k] += dc[k] * d;
  return alpha;
}

// A part of one piece, b (= 1 - a) linear from b0 to b1: IntegratePiece as is when b varies
// by at most a factor 2 along it, else split where b halves from its larger end (the
// Gauss rule needs ln b's singularity a part length away: the part's own ratio decides,
// not the piece's), the parts composited front to back.
inline double IntegratePart(double kappa, double b0, double b1, const double* c0, const double* c1,
                            double* c) {
  const double hi = std::max(b0, b1), lo = std::min(b0, b1);
  if (!(hi > 2 * lo)) return IntegratePiece(kappa, b0, b1, c0, c1, c);
  double cut_v[kMaxHalvingCuts], cut_b[kMaxHalvingCuts];
  const int n = HalvingCuts(b0, b1, cut_v, cut_b);
  double alpha = 0, u = 0, bu = b0, cu[3] = {c0[0], c0[1], c0[2]};
  for (int k = 0; k < 3; ++k) c[k] = 0;
  for (int j = 0; j <= n && 1 - alpha >= 1e-9; ++j) {
    const double bv = j == n ? b1 : cut_b[j];
    const double v = j == n ? 1.0 : cut_v[j];
    double cv[3], cp[3];
    for (int k = 0; k < 3; ++k) cv[k] = j == n ? c1[k] : c0[k] + v * (c1[k] - c0[k]);
    const double a = IntegratePiece(kappa * (v - u), bu, bv, cu, cv, cp);
    const double keep = 1 - alpha;
    for (int k = 0; k < 3; ++k) c[k] += keep * cp[k], cu[k] = cv[k];
    alpha += keep * a, u = v, bu = bv;
  }
  return alpha;
}

}  // namespace

Rgba TransferFunction::Integrate(float s_front, float s_back, float length) const {
  if (!(length > 0)) return {0, 0, 0, 0};
  auto pin = [](float s) {
    constexpr double kFar = 1e30;
    return s >= -kFar ? std::min(double(s), kFar) : -kFar;
  };
  const double sf = pin(s_front), sb = pin(s_back), ds = sb - sf;
  const double thickness = double(length) / unit_length_;
  const Node* nd = nodes_.data();
  const int last = int(nodes_.size()) - 1;
  // The model inside piece p (nodes p and p + 1; -1 below the first, `last` above).
  auto at = [&](int p, double s, double* b, double* rgb) {
    const Node& n0 = nd[std::clamp(p, 0, last)];
    const Node& n1 = nd[std::clamp(p + 1, 0, last)];
    const double w = n1.x > n0.x ? std::clamp((s - n0.x) / (n1.x - n0.x), 0.0, 1.0) : 0.0;
    *b = n0.b + w * (n1.b - n0.b);
    for (int k = 0; k < 3; ++k) rgb[k] = n0.rgb[k] + w * (n1.rgb[k] - n0.rgb[k]);
  };
  auto first_above = [&](double s) {
    return int(std::upper_bound(nodes_.begin(), nodes_.end(), s,
                                [](double v, const Node& n) { return v < n.x; }) -
               nodes_.begin());
  };
  double alpha = 0, col[3] = {0, 0, 0}, c[3];
  if (ds == 0) {
    double b, rgb[3];
    at(first_above(sf) - 1, sf, &b, rgb);
    alpha = IntegratePiece(thickness, b, b, rgb, rgb, col);
  } else {
    const bool up = ds > 0;
    // The piece the segment starts in, going its way from sf.
    int p = first_above(sf) - 1;
    if (!up && p >= 0 && nd[p].x == sf) --p;
    double s = sf, b0, rgb0[3];
    at(p, s, &b0, rgb0);
    for (;;) {
      const double e =
          up ? (p < last ? std::min(sb, nd[p + 1].x) : sb) : (p >= 0 ? std::max(sb, nd[p].x) : sb);
      double b1, rgb1[3];
      at(p, e, &b1, rgb1);
      const double a = IntegratePart(thickness * ((e - s) / ds), b0, b1, rgb0, rgb1, c);
      const double keep = 1 - alpha;
      for (int k = 0; k < 3; ++k) col[k] += keep * c[k];
      alpha += keep * a;
      if (e == sb || 1 - alpha < 1e-9) break;
      s = e, b0 = b1;
      for (int k = 0; k < 3; ++k) rgb0[k] = rgb1[k];
      p += up ? 1 : -1;
    }
  }
  return {float(col[0]), float(col[1]), float(col[2]), float(alpha)};
}

bool TransferFunction::ZeroOpacityOn(double lo, double hi) const {
  if (!(lo <= hi)) return false;
  auto above = [](double v, const Node& n) { return v < n.x; };
  auto below = [](const Node& n, double v) { return n.x < v; };
  const ptrdiff_t np = ptrdiff_t(nodes_.size());
  const ptrdiff_t first =
      std::max<ptrdiff_t>(0, std::upper_bound(nodes_.begin(), nodes_.end(), lo, above) -
                                 nodes_.begin() - 1);
  const ptrdiff_t last = std::min<ptrdiff_t>(
      np - 1, std::lower_bound(nodes_.begin(), nodes_.end(), hi, below) - nodes_.begin());
  for (ptrdiff_t i = first; i <= last; ++i)
    if (nodes_[size_t(i)].b != 1) return false;
  return true;
}

bool TransferFunction::PieceOn(double lo, double hi, TfPiece* piece) const {
  if (!(lo <= hi)) return false;
  const int last = int(nodes_.size()) - 1;
  const int p = int(std::upper_bound(nodes_.begin(), nodes_.end(), lo,
                                     [](double v, const Node& n) { return v < n.x; }) -
                    nodes_.begin()) -
                1;
  if (p >= 0 && p < last && !(hi <= nodes_[size_t(p) + 1].x)) return false;
  if (p < 0 && !(hi <= nodes_[0].x)) return false;
  FillPiece(p, piece);
  return true;
}

void TransferFunction::FillPiece(int p, TfPiece* piece) const {
  const int last = int(nodes_.size()) - 1;
  const Node& n0 = nodes_[size_t(std::clamp(p, 0, last))];
  const Node& n1 = nodes_[size_t(std::clamp(p + 1, 0, last))];
  const bool inner = p >= 0 && p < last;
  *piece = TfPiece();
  piece->x0 = n0.x;
  piece->inv_dx = inner ? 1 / (n1.x - n0.x) : 0.0;
  piece->b0 = float(n0.b);
  piece->a0 = float(1 - n0.b);
  piece->db = inner ? float(n1.b - n0.b) : 0.0f;
  piece->constant_colour = true;
  for (int k = 0; k < 3; ++k) {
    piece->c0[k] = float(n0.rgb[k]);
    piece->dc[k] = inner ? float(n1.rgb[k] - n0.rgb[k]) : 0.0f;
    piece->constant_colour = piece->constant_colour && piece->dc[k] == 0;
  }
  piece->inv_unit = float(1 / unit_length_);
  piece->max_neg_log = float(std::max(n0.neg_log, inner ? n1.neg_log : n0.neg_log));
  piece->neg_log_b0 = float(n0.neg_log);
}

int TransferFunction::PiecesOn(double lo, double hi, TfPiece* pieces, double* breaks,
                               int max) const {
  if (!(lo <= hi)) return 0;
  // One search for the piece holding lo (as PieceOn finds it), then the next ones in turn:
  // the nodes are strictly increasing, so piece p + 1 starts where piece p ends.
  const int last = int(nodes_.size()) - 1;
  int p = int(std::upper_bound(nodes_.begin(), nodes_.end(), lo,
                               [](double v, const Node& n) { return v < n.x; }) -
              nodes_.begin()) -
          1;
  for (int k = 0; k < max; ++k, ++p) {
    FillPiece(p, &pieces[k]);
    if (p + 1 > last || !(nodes_[size_t(p) + 1].x < hi)) return k + 1;
    breaks[k] = nodes_[size_t(p) + 1].x;
  }
  return 0;
}

TfSample TransferFunction::Evaluate(double s) const {
  const auto it = std::upper_bound(nodes_.begin(), nodes_.end(), s,
                                   [](double v, const Node& n) { return v < n.x; });
  const Node& n0 = it == nodes_.begin() ? nodes_.front() : *(it - 1);
  const Node& n1 = it == nodes_.end() ? nodes_.back() : *it;
  const double w = n1.x > n0.x ? std::clamp((s - n0.x) / (n1.x - n0.x), 0.0, 1.0) : 0.0;
  TfSample out;
  for (int k = 0; k < 3; ++k) out.rgb[k] = n0.rgb[k] + w * (n1.rgb[k] - n0.rgb[k]);
  out.sigma = -std::log(n0.b + w * (n1.b - n0.b)) / unit_length_;
  return out;
}

std::vector<double> TransferFunction::ControlScalars() const {
  std::vector<double> xs;
  xs.reserve(nodes_.size());
  for (const Node& n : nodes_) xs.push_back(n.x);
  return xs;
}

}  // namespace xmpvo
