// SPDX-License-Identifier: Apache-2.0
// Transfer functions a user recognises: named colour maps (the published tables of
// render/colormap_data.h) and opacity presets, turned into the control points of a
// TransferFunctionSpec (render/transfer_function.h), so the renderers see only those.
//
// Colour maps: viridis, magma, inferno, plasma, cividis, turbo, coolwarm (Moreland's cool to
// warm; also "cool-to-warm"), grayscale (also "gray", "grey"); NAME_r is NAME reversed. Each
// becomes the fewest table entries whose piecewise-linear interpolant stays within
// kColormapTolerance of every published entry (greedy: each point reaches as far as it can).
//
// Opacity presets, s relative to the scalar's range (0 = lo, 1 = hi), each opacity in [0, 1]
// (the opacity of a slab of thickness unit_length, as in TransferFunctionSpec):
//   constant:A                     A everywhere
//   ramp:TO or ramp:FROM,TO        linear from FROM (default 0) at s = 0 to TO at s = 1
//   peaks:S1,S2,...:WIDTH:MAX[:BASE]
//                                  iso-like tents: MAX at each S_i, falling linearly to BASE
//                                  (default 0) at distance WIDTH; where tents overlap the
//                                  larger holds; BASE elsewhere
// The same in JSON: that string, or {"preset": "constant", "opacity": A},
// {"preset": "ramp", "from": F, "to": T}, {"preset": "peaks", "at": [S1, ...], "width": W,
// "max": M, "base": B}.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "engine/util/status.h"
#include "render/transfer_function.h"

namespace xmpvo {

constexpr double kColormapTolerance = 0.5 / 255;

struct ColorPoint {
  double s = 0;
  std::array<float, 3> rgb{};
};

// The canonical names, in the order of the module comment.
std::vector<std::string> ColormapNames();
bool IsColormapName(const std::string& name);  // also aliases and NAME_r
// The control points of a colour map on s in [0, 1]; an unknown name is an error that
// lists the names.
Result<std::vector<ColorPoint>> Colormap(const std::string& name);
// The published table a map comes from (entry i at s = i / (n - 1)), NAME_r reversed.
Result<std::vector<std::array<float, 3>>> ColormapTableEntries(const std::string& name);

struct OpacityPreset {
  enum class Kind { kConstant, kRamp, kPeaks };
  Kind kind = Kind::kRamp;
  double from = 0, to = 0.3;  // ramp: at s = 0 and s = 1; constant: `to` everywhere
  std::vector<double> at;     // peaks: centres, increasing, in [0, 1]
  double width = 0.05;        // peaks: distance from a centre to the tent's foot
  double max = 0.9;           // peaks: opacity at a centre
  double base = 0;            // peaks: opacity away from the tents
};

// Used with a colour map that has no "opacity".
OpacityPreset DefaultOpacityPreset();

// The CLI syntax above; errors name `what` (e.g. "--opacity") and show the syntax.
Result<OpacityPreset> ParseOpacityPreset(const std::string& text, const std::string& what);
// The string or object form (render/json_reader.h's typed getters, unknown keys refused);
// errors name `source` and the JSON path `path` (e.g. "job.json: render.transfer_function"
// and "opacity").
Result<OpacityPreset> ParseOpacityPresetJson(const nlohmann::json& j, const std::string& source,
                                             const std::string& path);

// Knots (s, opacity) of the preset's piecewise-linear curve on [0, 1], s increasing, with
// s = 0 and s = 1 included.
std::vector<std::pair<double, double>> OpacityKnots(const OpacityPreset& preset);

// Colours `colors` with opacity `opacity`: a control point at every knot of either, so the
// result is exactly both piecewise-linear curves (colours hold beyond their end points).
std::vector<TfPoint> ComposeTransferPoints(const std::vector<ColorPoint>& colors,
                                           const std::vector<std::pair<double, double>>& opacity);

// The "colormap" and "opacity" keys of a transfer function's JSON object `tf` (called by
// ParseTransferFunction once the other keys are in `spec`): a colour map replaces the
// points (it excludes "points" and "absolute"); an opacity preset replaces the opacities of
// the colour map, of the points or, with neither, of DefaultTransferFunction().
Status ApplyTransferPresets(const nlohmann::json& tf, const std::string& source,
                            TransferFunctionSpec* spec);

// What `xmpvo render --tf VALUE --opacity PRESET` means ("" = option absent): VALUE is a
// colour-map name or a JSON file (LoadTransferFunction); PRESET replaces the opacities.
// Errors name the option.
Result<TransferFunctionSpec> TransferFunctionFromOptions(const std::string& tf,
                                                         const std::string& opacity);

}  // namespace xmpvo
