// SPDX-License-Identifier: Apache-2.0
// Named colour maps and opacity presets: the control points stay within 1/255 of the
// published tables, spot entries match the publications, the presets' curves are the ones
// documented, the composition is exact at every point, and every bad name or preset is an
// error naming the option or JSON path.
#include "render/colormap.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "render/transfer_function.h"

namespace xmpvo {
namespace {

// Piecewise-linear interpolation of control points (ends hold), independent of colormap.cpp.
double Lerp(const std::vector<TfPoint>& p, double s, int channel) {
  if (s <= p.front().s) return p.front().rgba[channel];
  if (s >= p.back().s) return p.back().rgba[channel];
  size_t i = 1;
  while (p[i].s < s) ++i;
  const double w = (s - p[i - 1].s) / (p[i].s - p[i - 1].s);
  return (1 - w) * p[i - 1].rgba[channel] + w * p[i].rgba[channel];
}

std::vector<TfPoint> AsPoints(const std::vector<ColorPoint>& c) {
  std::vector<TfPoint> p;
  for (const ColorPoint& x : c) p.push_back({x.s, {x.rgb[0], x.rgb[1], x.rgb[2], 0}});
  return p;
}

TEST(Colormap, EveryMapIsWithinOneStepOfItsPublishedTable) {
  const std::vector<std::string> names = ColormapNames();
  for (const char* required :
       {"viridis", "magma", "inferno", "plasma", "cividis", "turbo", "coolwarm", "grayscale"})
    EXPECT_NE(std::find(names.begin(), names.end(), required), names.end()) << required;
  for (const std::string& base : names)
    for (const std::string& name : {base, base + "_r"}) {
      Result<std::vector<ColorPoint>> map = Colormap(name);
      Result<std::vector<std::array<float, 3>>> table = ColormapTableEntries(name);
      ASSERT_TRUE(map.ok() && table.ok()) << name;
      const std::vector<TfPoint> points = AsPoints(map.value());
      EXPECT_EQ(points.front().s, 0.0) << name;
      EXPECT_EQ(points.back().s, 1.0) << name;
      const size_t n = table->size();
      double worst = 0;
      for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c)
          worst = std::max(worst, std::abs(Lerp(points, double(i) / double(n - 1), c) -
                                           double(table.value()[i][c])));
      EXPECT_LE(worst, kColormapTolerance + 1e-7) << name;
      EXPECT_LT(worst, 1.0 / 255) << name;
      if (n == 256) {
        EXPECT_LT(points.size(), n / 2) << name << ": the 256 entries should downsample";
      }
    }
}

TEST(Colormap, SpotEntriesMatchThePublishedTables) {
  struct Spot {
    const char* name;
    size_t index;
    std::array<float, 3> rgb;
  };
  // matplotlib's _cm_listed.py / _cm.py (first, middle and last entries).
  const Spot spots[] = {{"viridis", 0, {0.267004f, 0.004874f, 0.329415f}},
                        {"viridis", 255, {0.993248f, 0.906157f, 0.143936f}},
                        {"magma", 255, {0.987053f, 0.991438f, 0.749504f}},
                        {"inferno", 255, {0.988362f, 0.998364f, 0.644924f}},
                        {"plasma", 0, {0.050383f, 0.029803f, 0.527975f}},
                        {"cividis", 0, {0.0f, 0.135112f, 0.304751f}},
                        {"turbo", 0, {0.18995f, 0.07176f, 0.23217f}},
                        {"coolwarm", 0, {0.2298057f, 0.298717966f, 0.753683153f}},
                        {"coolwarm", 16, {0.865395197f, 0.86541021f, 0.865395561f}},
                        {"grayscale", 1, {1, 1, 1}}};
  for (const Spot& s : spots) {
    Result<std::vector<std::array<float, 3>>> t = ColormapTableEntries(s.name);
    ASSERT_TRUE(t.ok()) << s.name;
    ASSERT_LT(s.index, t->size()) << s.name;
    for (int c = 0; c < 3; ++c)
      EXPECT_FLOAT_EQ(t.value()[s.index][c], s.rgb[c]) << s.name << s.index;
  }
  // Reversed and aliases.
  EXPECT_FLOAT_EQ(ColormapTableEntries("viridis_r").value()[255][0], 0.267004f);
  EXPECT_TRUE(IsColormapName("cool-to-warm"));
  EXPECT_TRUE(IsColormapName("gray"));
  EXPECT_FALSE(IsColormapName("viridis.json"));
  Result<std::vector<ColorPoint>> bad = Colormap("virdis");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("virdis"), std::string::npos) << bad.message();
  EXPECT_NE(bad.message().find("cividis, turbo"), std::string::npos) << bad.message();
}

double OpacityOf(const std::vector<std::pair<double, double>>& k, double s) {
  std::vector<TfPoint> p;
  for (const auto& [x, a] : k) p.push_back({x, {0, 0, 0, float(a)}});
  return Lerp(p, s, 3);
}

TEST(OpacityPreset, TheCurvesAreTheDocumentedOnes) {
  auto knots = [](const std::string& text) {
    Result<OpacityPreset> p = ParseOpacityPreset(text, "--opacity");
    EXPECT_TRUE(p.ok()) << text << ": " << p.message();
    return p.ok() ? OpacityKnots(p.value()) : std::vector<std::pair<double, double>>{{0, 0}};
  };
  auto ramp = knots("ramp:0.9");
  EXPECT_NEAR(OpacityOf(ramp, 0), 0, 1e-7);
  EXPECT_NEAR(OpacityOf(ramp, 0.5), 0.45, 1e-7);
  EXPECT_NEAR(OpacityOf(ramp, 1), 0.9, 1e-7);
  auto ramp2 = knots("ramp:0.1,0.5");
  EXPECT_NEAR(OpacityOf(ramp2, 0.25), 0.2, 1e-7);
  auto flat = knots("constant:0.2");
  EXPECT_NEAR(OpacityOf(flat, 0.7), 0.2, 1e-7);
  auto peaks = knots("peaks:0.3,0.7:0.05:0.95");
  EXPECT_NEAR(OpacityOf(peaks, 0.3), 0.95, 1e-7);
  EXPECT_NEAR(OpacityOf(peaks, 0.325), 0.475, 1e-7);
  EXPECT_NEAR(OpacityOf(peaks, 0.675), 0.475, 1e-7);
  EXPECT_NEAR(OpacityOf(peaks, 0.5), 0, 1e-7);
  EXPECT_NEAR(OpacityOf(peaks, 0), 0, 1e-7);
  // Overlapping tents: the larger holds, with the crossing at the midpoint as a knot.
  auto overlap = knots("peaks:0.4,0.5:0.1:1:0.2");
  EXPECT_NEAR(OpacityOf(overlap, 0.45), 0.2 + 0.8 * 0.5, 1e-7);
  EXPECT_NEAR(OpacityOf(overlap, 0.42), 0.2 + 0.8 * 0.8, 1e-7);
  EXPECT_NEAR(OpacityOf(overlap, 0.9), 0.2, 1e-7);
  // A peak at the end of the range is cut there.
  auto edge = knots("peaks:1:0.2:0.8");
  EXPECT_EQ(edge.back().first, 1.0);
  EXPECT_NEAR(OpacityOf(edge, 1), 0.8, 1e-7);
  EXPECT_NEAR(OpacityOf(edge, 0.9), 0.4, 1e-7);
}

TEST(OpacityPreset, BadPresetsNameTheOptionAndShowTheSyntax) {
  for (const char* bad : {"ramp", "ramp:2", "ramp:0.1,0.2,0.3", "linear:0.5", "constant:x",
                          "peaks:0.3:0.05", "peaks:0.7,0.3:0.05:0.9", "peaks:0.5:0:0.9",
                          "peaks:0.5:0.1:0.5:0.8", "peaks:1.5:0.1:0.9", ""}) {
    Result<OpacityPreset> p = ParseOpacityPreset(bad, "--opacity");
    ASSERT_FALSE(p.ok()) << bad;
    EXPECT_NE(p.message().find("--opacity " + std::string(bad)), std::string::npos) << p.message();
  }
  EXPECT_NE(ParseOpacityPreset("linear:0.5", "--opacity").message().find("peaks:S1,S2"),
            std::string::npos);
}

TEST(OpacityPreset, CompositionIsExactlyBothCurves) {
  const std::vector<ColorPoint> colors = Colormap("turbo").value();
  const OpacityPreset preset = ParseOpacityPreset("peaks:0.25,0.6:0.03:0.9:0.01", "x").value();
  const std::vector<std::pair<double, double>> knots = OpacityKnots(preset);
  const std::vector<TfPoint> points = ComposeTransferPoints(colors, knots);
  const std::vector<TfPoint> color_points = AsPoints(colors);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 2000; ++i) {
    const double s = u(rng);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(Lerp(points, s, c), Lerp(color_points, s, c), 2e-7);
    EXPECT_NEAR(Lerp(points, s, 3), OpacityOf(knots, s), 2e-7);
  }
}

TEST(TransferFunctionPresets, JsonKeysAndTheirErrors) {
  Result<TransferFunctionSpec> a = ParseTransferFunction(
      R"({"colormap": "viridis", "range": [0, 2],
          "opacity": {"preset": "peaks", "at": [0.5], "width": 0.1, "max": 0.8}})",
      "a.json");
  ASSERT_TRUE(a.ok()) << a.message();
  EXPECT_FLOAT_EQ(a->points.front().rgba[0], 0.267004f);
  EXPECT_NEAR(Lerp(a->points, 0.5, 3), 0.8, 1e-6);
  EXPECT_NEAR(Lerp(a->points, 0.2, 3), 0.0, 1e-6);
  ASSERT_TRUE(a->range.has_value());
  EXPECT_TRUE(TransferFunction::Create(a.value(), 0, 1, 10).ok());

  // The string form, and an opacity preset over the default colours.
  Result<TransferFunctionSpec> b =
      ParseTransferFunction(R"({"colormap": "magma_r", "opacity": "ramp:0.2,0.6"})", "b.json");
  ASSERT_TRUE(b.ok()) << b.message();
  EXPECT_NEAR(Lerp(b->points, 0.5, 3), 0.4, 1e-6);
  Result<TransferFunctionSpec> c =
      ParseTransferFunction(R"({"opacity": {"preset": "constant", "opacity": 0.05}})", "c.json");
  ASSERT_TRUE(c.ok()) << c.message();
  const TransferFunctionSpec d = DefaultTransferFunction();
  EXPECT_NEAR(Lerp(c->points, 0.33, 1), d.points[1].rgba[1], 1e-6);
  EXPECT_NEAR(Lerp(c->points, 0.9, 3), 0.05, 1e-6);

  struct Bad {
    const char* json;
    std::vector<std::string> fragments;
  };
  const Bad bad[] = {
      {R"({"colormap": "virdis"})", {"x.json: colormap:", "virdis", "viridis, magma"}},
      {R"({"colormap": 3})", {"colormap: expected a name"}},
      {R"({"colormap": "viridis", "points": [[0, 1, 1, 1, 1], [1, 1, 1, 1, 1]]})", {"not both"}},
      {R"({"colormap": "viridis", "absolute": true})", {"absolute:", "range"}},
      {R"({"colormap": "viridis", "opacity": {"preset": "ramp", "too": 1}})",
       {"x.json: opacity.too: unknown key", "from, to"}},
      {R"({"colormap": "viridis", "opacity": {"preset": "ramp"}})", {"opacity.to: missing"}},
      {R"({"colormap": "viridis", "opacity": {"preset": "ramp", "to": "half"}})",
       {"x.json: opacity.to: expected a number, got a string"}},
      // Every mistake of the object at once, each with its JSON path.
      {R"({"colormap": "viridis", "opacity": {"preset": "peaks", "at": [0.5, "x"], "width": 0.1,
          "max": 1, "hieght": 2}})",
       {"x.json: opacity.at[1]: expected a number", "x.json: opacity.hieght: unknown key",
        "accepted here: preset, width, max, base, at"}},
      {R"({"colormap": "viridis", "opacity": {"preset": "peaks", "at": [0.5], "max": 1}})",
       {"opacity.width: missing"}},
      {R"({"colormap": "viridis", "opacity": {"preset": "peaks", "at": [2], "width": 0.1,
          "max": 1}})",
       {"peak position 2"}},
      {R"({"colormap": "viridis", "opacity": {"preset": "spike"}})",
       {"opacity.preset: unknown preset \"spike\"", "constant, ramp, peaks"}},
      {R"({"colormap": "viridis", "opacity": "ramp:7"})", {"x.json: opacity", "ramp:7"}},
      {R"({"colormap": "viridis", "opacity": [1]})", {"opacity: expected a preset"}},
      {R"({"opacity": "ramp:0.5", "absolute": true, "points": [[0, 1, 1, 1, 1], [1, 1, 1, 1,
          1]]})",
       {"opacity: presets are relative"}},
      {R"({"range": [0, 1]})", {"points: missing", "colormap"}},
  };
  for (const Bad& x : bad) {
    Result<TransferFunctionSpec> r = ParseTransferFunction(x.json, "x.json");
    ASSERT_FALSE(r.ok()) << x.json;
    for (const std::string& f : x.fragments)
      EXPECT_NE(r.message().find(f), std::string::npos) << x.json << "\n" << r.message();
  }
}

TEST(TransferFunctionPresets, CommandLineOptions) {
  Result<TransferFunctionSpec> a = TransferFunctionFromOptions("inferno", "peaks:0.5:0.1:0.7");
  ASSERT_TRUE(a.ok()) << a.message();
  EXPECT_NEAR(Lerp(a->points, 0.5, 3), 0.7, 1e-6);
  Result<TransferFunctionSpec> dflt = TransferFunctionFromOptions("cividis", "");
  ASSERT_TRUE(dflt.ok());
  const std::vector<std::pair<double, double>> k = OpacityKnots(DefaultOpacityPreset());
  EXPECT_NEAR(Lerp(dflt->points, 0.5, 3), OpacityOf(k, 0.5), 1e-6);
  Result<TransferFunctionSpec> none = TransferFunctionFromOptions("", "");
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->points.size(), DefaultTransferFunction().points.size());
  Result<TransferFunctionSpec> only_opacity = TransferFunctionFromOptions("", "constant:0.5");
  ASSERT_TRUE(only_opacity.ok());
  EXPECT_NEAR(Lerp(only_opacity->points, 0.1, 3), 0.5, 1e-6);

  Result<TransferFunctionSpec> typo = TransferFunctionFromOptions("viridiss", "");
  ASSERT_FALSE(typo.ok());
  EXPECT_NE(typo.message().find("--tf"), std::string::npos) << typo.message();
  EXPECT_NE(typo.message().find("colour map: viridis"), std::string::npos) << typo.message();
  Result<TransferFunctionSpec> bad_opacity = TransferFunctionFromOptions("viridis", "ramp:x");
  ASSERT_FALSE(bad_opacity.ok());
  EXPECT_NE(bad_opacity.message().find("--opacity ramp:x"), std::string::npos);
}

}  // namespace
}  // namespace xmpvo
