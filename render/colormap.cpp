// SPDX-License-Identifier: Apache-2.0
#include "render/colormap.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string_view>

#include <nlohmann/json.hpp>

#include "render/colormap_data.h"
#include "render/json_reader.h"

namespace xmpvo {

namespace {

using Json = nlohmann::json;

struct Alias {
  const char* alias;
  const char* name;
};
constexpr Alias kAliases[] = {
    {"cool-to-warm", "coolwarm"}, {"gray", "grayscale"}, {"grey", "grayscale"}};

constexpr const char* kOpacitySyntax =
    "expected constant:A, ramp:TO, ramp:FROM,TO or peaks:S1,S2,...:WIDTH:MAX[:BASE] (s and "
    "opacities from 0 to 1), e.g. ramp:0.9 or peaks:0.3,0.7:0.05:0.95";

std::string NameList() {
  std::string list;
  for (const std::string& n : ColormapNames()) list += (list.empty() ? "" : ", ") + n;
  return list + " (NAME_r reversed)";
}

// The table of `name` (alias resolved, "_r" stripped) and whether it is reversed.
const ColormapTable* FindTable(const std::string& name, bool* reversed) {
  std::string base = name;
  *reversed = base.size() > 2 && base.compare(base.size() - 2, 2, "_r") == 0;
  if (*reversed) base.resize(base.size() - 2);
  for (const Alias& a : kAliases)
    if (base == a.alias) base = a.name;
  for (const ColormapTable& t : ColormapTables())
    if (base == t.name) return &t;
  return nullptr;
}

bool ParseNumber(std::string_view s, double* out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
  return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(*out);
}

std::vector<std::string_view> Split(std::string_view s, char sep) {
  std::vector<std::string_view> parts;
  for (;;) {
    const size_t at = s.find(sep);
    parts.push_back(s.substr(0, at));
    if (at == std::string_view::npos) return parts;
    s.remove_prefix(at + 1);
  }
}

// The checks every preset needs however it was written; `where` prefixes the messages.
Status CheckPreset(const OpacityPreset& p, const std::string& where) {
  auto unit = [&](double x, const char* what) -> Status {
    if (!(x >= 0 && x <= 1))
      return Status::Error(where + what + " " + Json(x).dump() + " is outside [0, 1]");
    return Status::Ok();
  };
  using K = OpacityPreset::Kind;
  if (p.kind == K::kConstant) return unit(p.to, "opacity");
  if (p.kind == K::kRamp) {
    if (Status st = unit(p.from, "from"); !st.ok()) return st;
    return unit(p.to, "to");
  }
  if (p.at.empty()) return Status::Error(where + "at: give at least one peak position");
  for (size_t i = 0; i < p.at.size(); ++i) {
    if (Status st = unit(p.at[i], "peak position"); !st.ok()) return st;
    if (i > 0 && !(p.at[i] > p.at[i - 1]))
      return Status::Error(where + "peak positions must increase strictly (" +
                           Json(p.at[i - 1]).dump() + " then " + Json(p.at[i]).dump() + ")");
  }
  if (!(p.width > 0 && p.width <= 1))
    return Status::Error(where + "width " + Json(p.width).dump() +
                         " must be in (0, 1] (the distance from a peak to its foot)");
  if (Status st = unit(p.max, "max"); !st.ok()) return st;
  if (Status st = unit(p.base, "base"); !st.ok()) return st;
  if (p.base > p.max)
    return Status::Error(where + "base " + Json(p.base).dump() + " exceeds max " +
                         Json(p.max).dump() + " (peaks rise above the base)");
  return Status::Ok();
}

// Colour at s of piecewise-linear points (ends hold).
std::array<float, 3> ColorAt(const std::vector<ColorPoint>& c, double s) {
  if (s <= c.front().s) return c.front().rgb;
  if (s >= c.back().s) return c.back().rgb;
  const auto hi = std::upper_bound(c.begin(), c.end(), s,
                                   [](double x, const ColorPoint& p) { return x < p.s; });
  const ColorPoint& b = *hi;
  const ColorPoint& a = *(hi - 1);
  const double w = (s - a.s) / (b.s - a.s);
  std::array<float, 3> rgb;
  for (int k = 0; k < 3; ++k) rgb[k] = float((1 - w) * a.rgb[k] + w * b.rgb[k]);
  return rgb;
}

double OpacityAt(const std::vector<std::pair<double, double>>& o, double s) {
  if (s <= o.front().first) return o.front().second;
  if (s >= o.back().first) return o.back().second;
  const auto hi =
      std::upper_bound(o.begin(), o.end(), s, [](double x, const auto& p) { return x < p.first; });
  const auto& b = *hi;
  const auto& a = *(hi - 1);
  const double w = (s - a.first) / (b.first - a.first);
  return (1 - w) * a.second + w * b.second;
}

}  // namespace

std::vector<std::string> ColormapNames() {
  std::vector<std::string> names;
  for (const ColormapTable& t : ColormapTables()) names.push_back(t.name);
  return names;
}

bool IsColormapName(const std::string& name) {
  bool reversed;
  return FindTable(name, &reversed) != nullptr;
}

Result<std::vector<std::array<float, 3>>> ColormapTableEntries(const std::string& name) {
  bool reversed;
  const ColormapTable* t = FindTable(name, &reversed);
  if (!t) return Status::Error("unknown colour map \"" + name + "\"; known: " + NameList());
  std::vector<std::array<float, 3>> entries(size_t(t->size));
  for (int i = 0; i < t->size; ++i)
    for (int k = 0; k < 3; ++k) entries[size_t(i)][k] = t->rgb[i][k];
  if (reversed) std::reverse(entries.begin(), entries.end());
  return entries;
}

Result<std::vector<ColorPoint>> Colormap(const std::string& name) {
  Result<std::vector<std::array<float, 3>>> table = ColormapTableEntries(name);
  if (!table.ok()) return table.status();
  const std::vector<std::array<float, 3>>& e = table.value();
  const int n = int(e.size());
  auto at = [n](int i) { return double(i) / (n - 1); };
  // Whether the chord from entry i to entry j passes within the tolerance of those between.
  auto fits = [&](int i, int j) {
    for (int k = i + 1; k < j; ++k) {
      const double w = double(k - i) / (j - i);
      for (int c = 0; c < 3; ++c)
        if (std::abs((1 - w) * e[size_t(i)][c] + w * e[size_t(j)][c] - e[size_t(k)][c]) >
            kColormapTolerance)
          return false;
    }
    return true;
  };
  std::vector<ColorPoint> points = {{0.0, e[0]}};
  for (int i = 0; i < n - 1;) {
    int j = i + 1;
    while (j + 1 < n && fits(i, j + 1)) ++j;
    points.push_back({at(j), e[size_t(j)]});
    i = j;
  }
  return points;
}

OpacityPreset DefaultOpacityPreset() {
  OpacityPreset p;
  p.kind = OpacityPreset::Kind::kRamp;
  p.from = 0.01;
  p.to = 0.3;
  return p;
}

Result<OpacityPreset> ParseOpacityPreset(const std::string& text, const std::string& what) {
  const std::string where = what + " " + text + ": ";
  const std::vector<std::string_view> parts = Split(text, ':');
  auto numbers = [](std::string_view s, std::vector<double>* out) {
    for (std::string_view p : Split(s, ',')) {
      double x;
      if (!ParseNumber(p, &x)) return false;
      out->push_back(x);
    }
    return true;
  };
  OpacityPreset p;
  std::vector<double> a;
  bool good = parts.size() >= 2;
  if (good && parts[0] == "constant") {
    p.kind = OpacityPreset::Kind::kConstant;
    good = parts.size() == 2 && numbers(parts[1], &a) && a.size() == 1;
    if (good) p.to = a[0];
  } else if (good && parts[0] == "ramp") {
    p.kind = OpacityPreset::Kind::kRamp;
    good = parts.size() == 2 && numbers(parts[1], &a) && (a.size() == 1 || a.size() == 2);
    if (good) p.from = a.size() == 2 ? a[0] : 0, p.to = a.back();
  } else if (good && parts[0] == "peaks") {
    p.kind = OpacityPreset::Kind::kPeaks;
    std::vector<double> width, max, base;
    good = (parts.size() == 4 || parts.size() == 5) && numbers(parts[1], &p.at) &&
           numbers(parts[2], &width) && width.size() == 1 && numbers(parts[3], &max) &&
           max.size() == 1 && (parts.size() == 4 || (numbers(parts[4], &base) && base.size() == 1));
    if (good) {
      p.width = width[0];
      p.max = max[0];
      p.base = base.empty() ? 0 : base[0];
    }
  } else {
    good = false;
  }
  if (!good) return Status::Error(where + kOpacitySyntax);
  if (Status st = CheckPreset(p, where); !st.ok()) return st;
  return p;
}

Result<OpacityPreset> ParseOpacityPresetJson(const Json& j, const std::string& source,
                                             const std::string& path) {
  const std::string where = source + ": " + path;
  if (j.is_string()) return ParseOpacityPreset(j.get<std::string>(), where + ":");
  if (!j.is_object() || !j.contains("preset") || !j["preset"].is_string())
    return Status::Error(
        where + ": expected a preset string (" + kOpacitySyntax +
        ") or an object {\"preset\": \"constant\" | \"ramp\" | \"peaks\", ...}, got " + j.dump());
  JsonErrors errors(source);
  JsonObject in(j, path, &errors);
  const std::string kind = in.Get("preset")->get<std::string>();
  OpacityPreset p;
  std::vector<std::pair<const char*, double*>> keys;
  const char* needs = nullptr;  // the required keys, for the message
  if (kind == "constant") {
    p.kind = OpacityPreset::Kind::kConstant;
    keys = {{"opacity", &p.to}};
    needs = "opacity";
  } else if (kind == "ramp") {
    p.kind = OpacityPreset::Kind::kRamp;
    p.from = 0;
    keys = {{"from", &p.from}, {"to", &p.to}};
    needs = "to";
  } else if (kind == "peaks") {
    p.kind = OpacityPreset::Kind::kPeaks;
    keys = {{"width", &p.width}, {"max", &p.max}, {"base", &p.base}};
    needs = "at, width, max";
  } else {
    return Status::Error(source + ": " + in.Path("preset") + ": unknown preset \"" + kind +
                         "\" (presets: constant, ramp, peaks)");
  }
  auto required = [&](const char* key) {
    errors.Add(in.Path(key), std::string("missing (preset \"") + kind + "\" needs " + needs + ")");
  };
  for (const auto& [key, out] : keys) {
    const Json* v = in.Get(key);
    if (v)
      errors.Number(*v, in.Path(key), out);
    else if ((kind == "constant" && key == std::string("opacity")) ||
             (kind == "ramp" && key == std::string("to")) ||
             (kind == "peaks" && key != std::string("base")))
      required(key);
  }
  if (p.kind == OpacityPreset::Kind::kPeaks) {
    const Json* at = in.Get("at");
    if (!at) {
      required("at");
    } else if (!at->is_array() || at->empty()) {
      errors.Add(in.Path("at"), "expected an array of peak positions, e.g. [0.3, 0.7]");
    } else {
      p.at.assign(at->size(), 0);
      for (size_t i = 0; i < at->size(); ++i)
        errors.Number((*at)[i], JsonElement(in.Path("at"), i), &p.at[i]);
    }
  }
  in.Finish();
  if (!errors.ok()) return errors.status();
  // The ranges, as for the command line's form.
  if (Status st = CheckPreset(p, where + ": "); !st.ok()) return st;
  return p;
}

std::vector<std::pair<double, double>> OpacityKnots(const OpacityPreset& p) {
  using K = OpacityPreset::Kind;
  if (p.kind == K::kConstant) return {{0.0, p.to}, {1.0, p.to}};
  if (p.kind == K::kRamp) return {{0.0, p.from}, {1.0, p.to}};
  // The upper envelope of equal tents: its knots are the tents' feet and tops and, between
  // neighbouring tops, their crossing at the midpoint.
  std::vector<double> s = {0.0, 1.0};
  for (size_t i = 0; i < p.at.size(); ++i) {
    for (double x : {p.at[i] - p.width, p.at[i], p.at[i] + p.width}) s.push_back(x);
    if (i > 0) s.push_back(0.5 * (p.at[i - 1] + p.at[i]));
  }
  std::sort(s.begin(), s.end());
  std::vector<std::pair<double, double>> knots;
  for (double x : s) {
    if (x < 0 || x > 1 || (!knots.empty() && x - knots.back().first < 1e-12)) continue;
    double tent = 0;
    for (double c : p.at) tent = std::max(tent, 1 - std::abs(x - c) / p.width);
    knots.push_back({x, p.base + (p.max - p.base) * tent});
  }
  return knots;
}

std::vector<TfPoint> ComposeTransferPoints(const std::vector<ColorPoint>& colors,
                                           const std::vector<std::pair<double, double>>& opacity) {
  std::vector<double> s;
  for (const ColorPoint& c : colors) s.push_back(c.s);
  for (const auto& o : opacity) s.push_back(o.first);
  std::sort(s.begin(), s.end());
  std::vector<TfPoint> points;
  for (double x : s) {
    if (!points.empty() && x - points.back().s < 1e-12) continue;
    TfPoint p;
    p.s = x;
    const std::array<float, 3> rgb = ColorAt(colors, x);
    for (int k = 0; k < 3; ++k) p.rgba[k] = std::clamp(rgb[k], 0.0f, 1.0f);
    p.rgba[3] = float(std::clamp(OpacityAt(opacity, x), 0.0, 1.0));
    points.push_back(p);
  }
  return points;
}

Status ApplyTransferPresets(const Json& tf, const std::string& source, TransferFunctionSpec* spec) {
  const bool has_points = tf.contains("points");
  std::vector<ColorPoint> colors;
  if (tf.contains("colormap")) {
    const Json& c = tf["colormap"];
    if (!c.is_string())
      return Status::Error(source + ": colormap: expected a name (" + NameList() + "), got " +
                           c.dump());
    if (has_points)
      return Status::Error(source +
                           ": colormap: give either \"colormap\" or \"points\", not both (the "
                           "colour map makes the points)");
    if (spec->absolute)
      return Status::Error(source +
                           ": absolute: a colour map spans the range; give \"range\": [lo, hi] "
                           "in field units instead");
    Result<std::vector<ColorPoint>> map = Colormap(c.get<std::string>());
    if (!map.ok()) return Status::Error(source + ": colormap: " + map.message());
    colors = std::move(map.value());
  } else {
    if (spec->absolute)
      return Status::Error(source +
                           ": opacity: presets are relative to the range; drop \"absolute\" or "
                           "write the opacities into the points");
    const std::vector<TfPoint>& from = has_points ? spec->points : DefaultTransferFunction().points;
    for (const TfPoint& p : from) colors.push_back({p.s, {p.rgba[0], p.rgba[1], p.rgba[2]}});
  }
  OpacityPreset preset = DefaultOpacityPreset();
  if (tf.contains("opacity")) {
    Result<OpacityPreset> o = ParseOpacityPresetJson(tf["opacity"], source, "opacity");
    if (!o.ok()) return o.status();
    preset = o.value();
  }
  spec->points = ComposeTransferPoints(colors, OpacityKnots(preset));
  return Status::Ok();
}

Result<TransferFunctionSpec> TransferFunctionFromOptions(const std::string& tf,
                                                         const std::string& opacity) {
  TransferFunctionSpec spec = DefaultTransferFunction();
  std::vector<ColorPoint> colors;
  if (!tf.empty() && IsColormapName(tf)) {
    colors = Colormap(tf).value();
  } else {
    if (!tf.empty()) {
      Result<TransferFunctionSpec> loaded = LoadTransferFunction(tf);
      if (!loaded.ok()) {
        std::string hint;
        if (tf.find('/') == std::string::npos && tf.find('.') == std::string::npos)
          hint = " (--tf takes a colour map: " + NameList() + "; or a JSON file)";
        return Status::Error("--tf: " + loaded.message() + hint);
      }
      spec = std::move(loaded).value();
    }
    if (opacity.empty()) return spec;
    if (spec.absolute)
      return Status::Error("--opacity: " + tf +
                           " has absolute control points (field values); presets are relative "
                           "to the range: drop --opacity or \"absolute\"");
    for (const TfPoint& p : spec.points) colors.push_back({p.s, {p.rgba[0], p.rgba[1], p.rgba[2]}});
  }
  OpacityPreset preset = DefaultOpacityPreset();
  if (!opacity.empty()) {
    Result<OpacityPreset> o = ParseOpacityPreset(opacity, "--opacity");
    if (!o.ok()) return o.status();
    preset = o.value();
  }
  spec.points = ComposeTransferPoints(colors, OpacityKnots(preset));
  return spec;
}

}  // namespace xmpvo
