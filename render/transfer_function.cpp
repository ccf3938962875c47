#include "render/transfer_function.h"

#include <algorithm>
#include <cmath>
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
  std::vector<double> at(np);
  for (size_t i = 0; i < np; ++i)
    at[i] = spec.absolute ? spec.points[i].s : tf.lo_ + spec.points[i].s * (tf.hi_ - tf.lo_);
  for (size_t i = 1; i < np; ++i)
    if (!(at[i] > at[i - 1]))
      return Status::Error("transfer function: control points " + std::to_string(i - 1) + " and " +
                           std::to_string(i) +
                           " fall on the same scalar value once resolved against the range");

  constexpr int n = kTableSize;
  tf.table_lo_ = at.front();
  const double step = (at.back() - at.front()) / (n - 1);
  tf.inv_step_ = 1.0 / step;
  tf.table_lo_f_ = float(tf.table_lo_);
  tf.inv_step_f_ = float(tf.inv_step_);
  tf.value_.resize(n);
  tf.slope_.resize(n);
  tf.prefix_.resize(n);
  size_t seg = 0;
  for (int i = 0; i < n; ++i) {
    const double s = i == n - 1 ? at.back() : tf.table_lo_ + i * step;
    while (seg + 2 < np && s > at[seg + 1]) ++seg;
    const double w = std::clamp((s - at[seg]) / (at[seg + 1] - at[seg]), 0.0, 1.0);
    double rgba[4];
    for (int c = 0; c < 4; ++c)
      rgba[c] = (1 - w) * spec.points[seg].rgba[c] + w * spec.points[seg + 1].rgba[c];
    const double sigma = -std::log1p(-std::min(rgba[3], kMaxOpacity)) / tf.unit_length_;
    tf.value_[i] = {float(sigma), float(sigma * rgba[0]), float(sigma * rgba[1]),
                    float(sigma * rgba[2])};
  }
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 4; ++c) {
      tf.slope_[i][c] = i + 1 < n ? tf.value_[i + 1][c] - tf.value_[i][c] : 0.0f;
      tf.prefix_[i][c] =
          i == 0 ? 0.0
                 : tf.prefix_[i - 1][c] + 0.5 * (double(tf.value_[i - 1][c]) + tf.value_[i][c]);
    }
  return tf;
}

}  // namespace xmpvo
