// SPDX-License-Identifier: Apache-2.0
// The transfer function: JSON errors name the source and the bad value's path; Integrate
// against closed forms (constant scalar), additivity of optical depth, the end points
// holding outside the range, the degenerate segments (zero length, s_front == s_back), and
// against an adaptive quadrature of the model written here (optical depths 0 to 50, control
// points 1e-3 apart, both directions); Evaluate against the model's definition.
#include "render/transfer_function.h"

#include "render/segment_integral.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

namespace xmpvo {
namespace {

TEST(TransferFunctionParse, BothPointFormsAndOptions) {
  Result<TransferFunctionSpec> a = ParseTransferFunction(
      R"({"points": [[0, 1, 0, 0, 0.5], [1, 0, 0, 1, 0.25]], "range": [2, 4],
          "unit_length": 0.5})",
      "a.json");
  ASSERT_TRUE(a.ok()) << a.message();
  ASSERT_EQ(a->points.size(), 2u);
  EXPECT_EQ(a->points[1].s, 1.0);
  EXPECT_FLOAT_EQ(a->points[1].rgba[2], 1.0f);
  EXPECT_FLOAT_EQ(a->points[1].rgba[3], 0.25f);
  ASSERT_TRUE(a->range.has_value());
  EXPECT_EQ((*a->range)[1], 4.0);
  EXPECT_EQ(*a->unit_length, 0.5);
  EXPECT_FALSE(a->absolute);

  Result<TransferFunctionSpec> b = ParseTransferFunction(
      R"({"absolute": true, "points": [{"s": -3, "rgba": [0, 0.5, 1, 0]},
                                       {"s": 7.5, "rgba": [1, 1, 1, 1]}]})",
      "b.json");
  ASSERT_TRUE(b.ok()) << b.message();
  EXPECT_TRUE(b->absolute);
  EXPECT_EQ(b->points[0].s, -3.0);
  EXPECT_FLOAT_EQ(b->points[0].rgba[1], 0.5f);
  EXPECT_FALSE(b->range.has_value());
  EXPECT_FALSE(b->unit_length.has_value());
}

TEST(TransferFunctionParse, ErrorsNameSourceAndPath) {
  const std::string two = R"([0, 0, 0, 0, 0], [1, 1, 1, 1, 1])";
  struct Case {
    std::string json;
    std::vector<std::string> expect;  // fragments of the message
  };
  const std::vector<Case> cases = {
      {"{\"points\": [", {"not valid JSON"}},
      {"[1, 2]", {"expected a JSON object"}},
      {"{}", {"points: missing"}},
      {"{\"points\": 3}", {"points: expected an array"}},
      {"{\"points\": [[0, 0, 0, 0, 0]]}", {"points:", "at least 2"}},
      {"{\"points\": [" + two + "], \"colour\": 1}", {"colour: unknown key", "unit_length"}},
      {"{\"points\": [[0, 0, 0, 0, 0], [0, 1, 1, 1, 1]]}", {"points[1]", "increase strictly"}},
      {"{\"points\": [[0.5, 0, 0, 0, 0], [0.2, 1, 1, 1, 1]]}", {"points[1]", "0.5"}},
      {"{\"points\": [[0, 0, 0, 0, 0], [1, 1, 1.5, 1, 1]]}", {"points[1][2]", "green", "[0, 1]"}},
      {"{\"points\": [[0, 0, 0, 0, -0.1], [1, 1, 1, 1, 1]]}", {"points[0][4]", "opacity"}},
      {"{\"points\": [[0, 0, 0, 0, 0], [1, 1, 1, 1]]}", {"points[1]", "5 numbers"}},
      {"{\"points\": [[0, 0, 0, 0, 0], [1, 1, \"x\", 1, 1]]}",
       {"points[1][2]", "expected a number"}},
      {"{\"points\": [{\"s\": 0, \"rgba\": [0, 0, 0, 0]}, {\"s\": 1, \"rgba\": [0, 0, 0, 2]}]}",
       {"points[1].rgba[3]", "opacity", "outside [0, 1]"}},
      {"{\"points\": [{\"s\": 0, \"rgba\": [0, 0, 0, 0], \"w\": 1}, {\"s\": 1, \"rgba\": [0, 0, 0, "
       "0]}]}",
       {"points[0].w", "unknown key"}},
      {"{\"points\": [{\"s\": 0}, {\"s\": 1, \"rgba\": [0, 0, 0, 0]}]}",
       {"points[0]", "\"s\" and \"rgba\""}},
      {"{\"points\": [{\"s\": 0, \"rgba\": [0, 0, 0]}, {\"s\": 1, \"rgba\": [0, 0, 0, 0]}]}",
       {"points[0].rgba", "4 numbers"}},
      {"{\"points\": [" + two + "], \"range\": [1, 0]}", {"range", "lo < hi"}},
      {"{\"points\": [" + two + "], \"range\": [1]}", {"range", "[lo, hi]"}},
      {"{\"points\": [" + two + "], \"range\": [0, 1], \"absolute\": true}", {"range", "absolute"}},
      {"{\"points\": [" + two + "], \"unit_length\": 0}", {"unit_length", "positive"}},
      {"{\"points\": [" + two + "], \"unit_length\": -2}", {"unit_length", "positive"}},
      {"{\"points\": [" + two + "], \"unit_length\": \"big\"}",
       {"unit_length", "expected a number"}},
      {"{\"points\": [" + two + "], \"absolute\": 1}", {"absolute", "true or false"}},
  };
  for (const Case& c : cases) {
    Result<TransferFunctionSpec> r = ParseTransferFunction(c.json, "tf.json");
    ASSERT_FALSE(r.ok()) << c.json;
    EXPECT_EQ(r.message().rfind("tf.json: ", 0), 0u) << r.message();
    for (const std::string& f : c.expect)
      EXPECT_NE(r.message().find(f), std::string::npos)
          << "'" << f << "' not in: " << r.message() << "\n  for " << c.json;
  }
}

TEST(TransferFunctionParse, LoadNamesTheFile) {
  Result<TransferFunctionSpec> missing = LoadTransferFunction("/nonexistent/dir/tf.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("/nonexistent/dir/tf.json"), std::string::npos);

  const std::string path = testing::TempDir() + "/xmpvo_tf_test.json";
  {
    std::ofstream out(path);
    out << R"({"points": [[0, 0, 0, 0, 0], [1, 1, 1, 1, 7]]})";
  }
  Result<TransferFunctionSpec> bad = LoadTransferFunction(path);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find(path + ": points[1][4]"), std::string::npos) << bad.message();
  std::remove(path.c_str());
}

TEST(TransferFunctionCreate, RangesAndErrors) {
  const TransferFunctionSpec def = DefaultTransferFunction();
  Result<TransferFunction> tf = TransferFunction::Create(def, 2, 6, 100);
  ASSERT_TRUE(tf.ok()) << tf.message();
  EXPECT_EQ(tf->lo(), 2);
  EXPECT_EQ(tf->hi(), 6);
  EXPECT_DOUBLE_EQ(tf->unit_length(), 2.0);  // diagonal / 50

  // A constant field cannot place relative points...
  Result<TransferFunction> flat = TransferFunction::Create(def, 3, 3, 1);
  ASSERT_FALSE(flat.ok());
  EXPECT_NE(flat.message().find("range"), std::string::npos);
  // ...but absolute points, or an explicit range, work.
  TransferFunctionSpec ranged = def;
  ranged.range = std::array<double, 2>{0, 10};
  EXPECT_TRUE(TransferFunction::Create(ranged, 3, 3, 1).ok());
  TransferFunctionSpec absolute = def;
  absolute.absolute = true;
  Result<TransferFunction> abs_tf = TransferFunction::Create(absolute, 3, 3, 1);
  ASSERT_TRUE(abs_tf.ok());
  EXPECT_EQ(abs_tf->lo(), 0);
  EXPECT_EQ(abs_tf->hi(), 1);

  // Specs built in code get the parser's checks.
  TransferFunctionSpec one;
  one.points = {{0, {1, 1, 1, 1}}};
  EXPECT_FALSE(TransferFunction::Create(one, 0, 1, 1).ok());
  TransferFunctionSpec backwards = def;
  std::swap(backwards.points[0], backwards.points[1]);
  EXPECT_FALSE(TransferFunction::Create(backwards, 0, 1, 1).ok());
}

// A transfer function of one colour and opacity everywhere.
TransferFunction Constant(float r, float g, float b, float a, double unit_length) {
  TransferFunctionSpec spec;
  spec.points = {{0, {r, g, b, a}}, {1, {r, g, b, a}}};
  spec.unit_length = unit_length;
  return TransferFunction::Create(spec, 0, 1, 1).value();
}

TEST(TransferFunctionIntegrate, ConstantIsAnalytic) {
  const double ul = 0.25;
  const TransferFunction tf = Constant(0.2f, 0.6f, 1.0f, 0.3f, ul);
  const double sigma = -std::log(1 - 0.3) / ul;
  for (double len : {1e-6, 1e-3, 0.05, 0.25, 1.0, 4.0}) {
    // Anywhere, in any direction, inside or outside the range.
    for (auto [sf, sb] : {std::pair{0.5f, 0.5f}, {0.1f, 0.9f}, {0.9f, 0.1f}, {-3.0f, 5.0f}}) {
      const Rgba c = tf.Integrate(sf, sb, float(len));
      const double alpha = 1 - std::exp(-sigma * len);
      EXPECT_NEAR(c[3], alpha, 1e-6 * alpha + 1e-9) << len;
      EXPECT_NEAR(c[0], 0.2 * alpha, 1e-6 * alpha + 1e-9);
      EXPECT_NEAR(c[1], 0.6 * alpha, 1e-6 * alpha + 1e-9);
      EXPECT_NEAR(c[2], 1.0 * alpha, 1e-6 * alpha + 1e-9);
    }
  }
  // A slab of unit_length has the control points' opacity.
  EXPECT_NEAR(tf.Integrate(0.3f, 0.3f, float(ul))[3], 0.3, 1e-6);
}

TEST(TransferFunctionIntegrate, DegenerateSegments) {
  const TransferFunction tf = TransferFunction::Create(DefaultTransferFunction(), 0, 1, 1).value();
  for (float s : {-1.0f, 0.0f, 0.4f, 1.0f, 2.0f}) {
    const Rgba z = tf.Integrate(s, s + 0.1f, 0.0f);
    for (float x : z) EXPECT_EQ(x, 0.0f);
    const Rgba neg = tf.Integrate(s, s, -1.0f);
    for (float x : neg) EXPECT_EQ(x, 0.0f);
  }
  // s_front == s_back is the point value: the limit of ever shorter scalar intervals, with
  // no cancellation blow-up on the way. Attenuation inside the segment weighs the front's
  // colour more, a first-order effect bounded by |dc/ds| ds (|dc/ds| < 2.4 here).
  for (float s : {0.123f, 0.5f, 0.77f}) {
    const Rgba point = tf.Integrate(s, s, 0.1f);
    for (float ds : {1e-2f, 1e-4f, 1e-6f}) {
      const Rgba near = tf.Integrate(s - ds, s + ds, 0.1f);
      for (int c = 0; c < 4; ++c) EXPECT_NEAR(near[c], point[c], 2.4 * ds + 1e-6) << s << " " << ds;
    }
    EXPECT_GT(point[3], 0);
  }
  // Zero opacity everywhere: nothing.
  const TransferFunction clear = Constant(1, 1, 1, 0, 1);
  for (float x : clear.Integrate(0.2f, 0.8f, 10.0f)) EXPECT_EQ(x, 0.0f);
  // NaN scalars do not poison the result.
  const Rgba nan = tf.Integrate(std::nanf(""), 0.5f, 0.1f);
  for (float x : nan) EXPECT_TRUE(std::isfinite(x));
}

TEST(TransferFunctionIntegrate, EndPointsHoldOutsideTheRange) {
  TransferFunctionSpec spec;
  spec.points = {{0, {1, 0, 0, 0.2f}}, {1, {0, 0, 1, 0.6f}}};
  spec.unit_length = 1;
  const TransferFunction tf = TransferFunction::Create(spec, 10, 20, 1).value();
  const double s_lo = -std::log(1 - 0.2), s_hi = -std::log(1 - 0.6);
  const Rgba below = tf.Integrate(0.0f, 9.0f, 0.5f);
  EXPECT_NEAR(below[3], 1 - std::exp(-s_lo * 0.5), 1e-6);
  EXPECT_NEAR(below[0], below[3], 1e-6);
  EXPECT_NEAR(below[2], 0, 1e-7);
  const Rgba above = tf.Integrate(25.0f, 21.0f, 0.5f);
  EXPECT_NEAR(above[3], 1 - std::exp(-s_hi * 0.5), 1e-6);
  EXPECT_NEAR(above[2], above[3], 1e-6);
  // Half below the range and half in it: the optical depth is the sum of both parts.
  const double tau_in = -std::log(1 - tf.Integrate(10.0f, 15.0f, 1.0f)[3]);
  const double tau_out = -std::log(1 - tf.Integrate(5.0f, 10.0f, 1.0f)[3]);
  const double tau_all = -std::log(1 - tf.Integrate(5.0f, 15.0f, 2.0f)[3]);
  EXPECT_NEAR(tau_all, tau_in + tau_out, 1e-5);
  EXPECT_NEAR(tau_out, s_lo, 1e-5);
}

// Compositing the front half over the back half of a segment gives the whole segment:
// exact for the optical depth, and for the colour when it is constant.
TEST(TransferFunctionIntegrate, OpticalDepthIsAdditive) {
  TransferFunctionSpec spec;
  spec.points = {{0, {0.3f, 0.7f, 0.1f, 0.01f}},
                 {0.4, {0.3f, 0.7f, 0.1f, 0.5f}},
                 {1, {0.3f, 0.7f, 0.1f, 0.2f}}};
  spec.unit_length = 0.1;
  const TransferFunction tf = TransferFunction::Create(spec, 0, 1, 1).value();
  for (auto [sf, sb] : {std::pair{0.1f, 0.9f},
                        {0.9f, 0.05f},
                        {0.39f, 0.41f},
                        {-0.5f, 0.6f},
                        {0.5f, 0.5f},
                        {0.2f, 0.2003f}}) {
    for (float len : {0.01f, 0.1f, 0.5f}) {
      const float mid = 0.5f * (sf + sb);
      const Rgba whole = tf.Integrate(sf, sb, len);
      const Rgba front = tf.Integrate(sf, mid, len / 2);
      const Rgba back = tf.Integrate(mid, sb, len / 2);
      for (int c = 0; c < 4; ++c)
        EXPECT_NEAR(front[c] + (1 - front[3]) * back[c], whole[c], 2e-6)
            << sf << " " << sb << " " << len << " channel " << c;
    }
  }
}

// The optical depth of a long segment is the integral of sigma, checked against a fine
// midpoint rule over point values (which Integrate gives for s_front == s_back).
TEST(TransferFunctionIntegrate, MatchesQuadratureOfPointValues) {
  const TransferFunction tf = TransferFunction::Create(DefaultTransferFunction(), 0, 1, 1).value();
  auto sigma_at = [&](float s) { return -std::log(1.0 - tf.Integrate(s, s, 1e-3f)[3]) / 1e-3; };
  for (auto [a, b] : {std::pair{0.0f, 1.0f}, {0.1f, 0.15f}, {0.7f, 0.2f}, {-0.2f, 1.3f}}) {
    const int n = 20000;
    double sum = 0;
    for (int i = 0; i < n; ++i) sum += sigma_at(a + (b - a) * (float(i) + 0.5f) / n);
    const double mean = sum / n;
    const double tau = -std::log(1.0 - tf.Integrate(a, b, 1.0f)[3]);
    EXPECT_NEAR(tau, mean, 2e-4 * mean) << a << " " << b;
  }
}

// 100,000 nested brackets crashed the process (the message dumped the value recursively).
TEST(TransferFunction, DeepNestingAndHugeNumbersAreRefusedWithThePosition) {
  const std::string deep = "{\"points\": " + std::string(100000, '[') + std::string(100000, ']') + "}";
  Result<TransferFunctionSpec> r = ParseTransferFunction(deep, "tf.json");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message().rfind("tf.json:1:", 0), 0u) << r.message().substr(0, 200);
  EXPECT_NE(r.message().find("nested deeper than"), std::string::npos);
  EXPECT_LT(r.message().size(), 200u);
  Result<TransferFunctionSpec> big =
      ParseTransferFunction("{\"points\": [[0, 0, 0, 0, 0], [1e400, 1, 1, 1, 1]]}", "tf.json");
  ASSERT_FALSE(big.ok());
  EXPECT_EQ(big.message().rfind("tf.json:1:31: the number 1e400", 0), 0u) << big.message();
  Result<TransferFunctionSpec> key = ParseTransferFunction(
      "{\"" + std::string(100000, 'k') + "\": 1, \"points\": []}", "tf.json");
  ASSERT_FALSE(key.ok());
  EXPECT_LT(key.message().size(), 200u) << key.message().substr(0, 200);
}

// The documented model, straight from the control points (no Create): rgb and opacity
// linear in s, the ends held, opacity clamped to 1 - 1e-6, sigma = -ln(1 - a) / unit.
struct ModelTf {
  std::vector<double> s;
  std::vector<std::array<double, 4>> rgba;
  double unit = 1;
  // xmpvo's function of these control points (relative s on the range [0, 1]) with
  // `unit_length`; afterwards rgba holds what the spec's floats hold.
  TransferFunction Make(double unit_length) {
    TransferFunctionSpec spec;
    for (size_t i = 0; i < s.size(); ++i)
      spec.points.push_back(
          {s[i], {float(rgba[i][0]), float(rgba[i][1]), float(rgba[i][2]), float(rgba[i][3])}});
    for (size_t i = 0; i < s.size(); ++i)
      for (int c = 0; c < 4; ++c) rgba[i][c] = spec.points[i].rgba[c];
    spec.unit_length = unit_length;
    unit = unit_length;
    return TransferFunction::Create(spec, 0, 1, 1).value();
  }
  std::array<double, 4> At(double x) const {
    if (x <= s.front()) return rgba.front();
    if (x >= s.back()) return rgba.back();
    size_t i = 0;
    while (x > s[i + 1]) ++i;
    const double w = (x - s[i]) / (s[i + 1] - s[i]);
    std::array<double, 4> out;
    for (int c = 0; c < 4; ++c)
      out[c] = (1 - w) * std::min(rgba[i][c], c == 3 ? 1 - 1e-6 : 1.0) +
               w * std::min(rgba[i + 1][c], c == 3 ? 1 - 1e-6 : 1.0);
    return out;
  }
  double Sigma(double x) const { return -std::log(1 - At(x)[3]) / unit; }
};

// Adaptive Simpson with the usual Richardson error estimate.
double AdaptiveSimpson(const std::function<double(double)>& f, double a, double b, double fa,
                       double fm, double fb, double whole, double tol, int depth) {
  const double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
  const double flm = f(lm), frm = f(rm);
  const double left = (m - a) / 6 * (fa + 4 * flm + fm), right = (b - m) / 6 * (fm + 4 * frm + fb);
  if (depth <= 0 || std::abs(left + right - whole) <= 15 * tol)
    return left + right + (left + right - whole) / 15;
  return AdaptiveSimpson(f, a, m, fa, flm, fm, left, tol / 2, depth - 1) +
         AdaptiveSimpson(f, m, b, fm, frm, fb, right, tol / 2, depth - 1);
}
double Simpson(const std::function<double(double)>& f, double a, double b, double tol) {
  if (!(b > a)) return 0;
  const double fa = f(a), fm = f(0.5 * (a + b)), fb = f(b);
  return AdaptiveSimpson(f, a, b, fa, fm, fb, (b - a) / 6 * (fa + 4 * fm + fb), tol, 40);
}

// The segment integral by brute force: split where s crosses a control point (the model
// is smooth in between), the optical depth by adaptive quadrature of sigma, the colour by
// adaptive quadrature of c sigma exp(-tau(t)) whose tau(t) is an inner one.
// Returns premultiplied rgb, alpha and the optical depth.
std::array<double, 5> Reference(const ModelTf& m, double sf, double sb, double len) {
  std::vector<double> cuts = {0, len};
  for (double x : m.s)
    if ((x - sf) * (x - sb) < 0) cuts.push_back(len * (x - sf) / (sb - sf));
  std::sort(cuts.begin(), cuts.end());
  auto s_at = [&](double t) { return sb == sf ? sf : sf + (sb - sf) * (t / len); };
  auto sigma = [&](double t) { return m.Sigma(s_at(t)); };
  std::array<double, 5> out{0, 0, 0, 0, 0};
  double tau0 = 0;
  for (size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double a = cuts[i], b = cuts[i + 1];
    auto tau = [&](double t) { return tau0 + Simpson(sigma, a, t, 1e-13); };
    for (int c = 0; c < 3; ++c)
      out[c] += Simpson([&](double t) { return m.At(s_at(t))[c] * sigma(t) * std::exp(-tau(t)); },
                        a, b, 1e-10);
    tau0 = tau(b);
  }
  out[3] = -std::expm1(-tau0);
  out[4] = tau0;
  return out;
}

TEST(TransferFunctionIntegrate, MatchesAdaptiveQuadratureOfTheModel) {
  // Close control points (1e-3 apart), opacity from 0 to near 1, colours that change fast.
  ModelTf m;
  m.s = {0.0, 0.3, 0.301, 0.6, 0.8, 1.0};
  m.rgba = {{0.0, 0.2, 1.0, 0.0}, {1.0, 0.0, 0.3, 0.9},  {0.2, 1.0, 0.0, 0.2},
            {1.0, 1.0, 0.0, 0.6}, {0.0, 0.5, 1.0, 0.99}, {1.0, 0.0, 0.0, 0.05}};
  const TransferFunction tf = m.Make(0.1);
  const std::vector<std::pair<double, double>> ranges = {
      {0.1, 0.9}, {0.9, 0.1},   {0.299, 0.302}, {0.302, 0.299}, {0.3005, 0.3005},
      {0.0, 0.3}, {0.75, 0.85}, {0.85, 0.75},   {-0.2, 0.05},   {0.95, 1.3},
      {0.5, 0.5}, {0.79, 0.79}, {0.2, 0.2001},  {0.0, 1.0},     {1.0, 0.0}};
  double worst = 0, max_depth = 0;
  for (const auto& [sf, sb] : ranges)
    for (double len : {0.0, 1e-5, 1e-3, 0.01, 0.05, 0.2, 0.5, 1.0, 2.0}) {
      const float f = float(sf), b = float(sb);
      const std::array<double, 5> want = Reference(m, f, b, float(len));
      const Rgba got = tf.Integrate(f, b, float(len));
      max_depth = std::max(max_depth, want[4]);
      for (int c = 0; c < 4; ++c) {
        worst = std::max(worst, std::abs(got[c] - want[c]));
        EXPECT_NEAR(got[c], want[c], 1e-6)
            << "s " << sf << " -> " << sb << ", length " << len << ", channel " << c;
      }
      if (len == 0) {
        for (float x : got) EXPECT_EQ(x, 0.0f);
      }
    }
  std::printf("[ info ] worst |Integrate - adaptive quadrature| %.3g, optical depths to %.3g\n",
              worst, max_depth);
  EXPECT_GT(max_depth, 50);  // the thick end of the range is covered
}

// Eight sub-segments of [sf, sb] for SegmentIntegral8's lanes, lengths spread over a
// decade around `scale`.
void LaneSegments(float sf, float sb, double scale, float f[8], float b[8], float len[8]) {
  for (int l = 0; l < 8; ++l) {
    f[l] = sf + (sb - sf) * float(l) / 16;
    b[l] = sb - (sb - sf) * float(7 - l) / 32;
    len[l] = float(scale * (0.3 + 0.2 * l));
  }
}

// SegmentIntegral8, the splat's vector path: segments inside one piece (PieceOn) with
// optical depth <= 1, 8 per call, against the same adaptive quadrature (1e-5, the issue's
// bound) and against the scalar Integrate; thicker lanes are handed back, never computed.
TEST(TransferFunctionIntegrate, VectorPathMatchesQuadratureAndScalar) {
  ModelTf m;
  m.s = {0.0, 0.3, 0.301, 0.6, 0.8, 1.0};
  m.rgba = {{0.0, 0.2, 1.0, 0.0}, {1.0, 0.0, 0.3, 0.9},  {0.2, 1.0, 0.0, 0.2},
            {1.0, 1.0, 0.0, 0.6}, {0.0, 0.5, 1.0, 0.99}, {1.0, 0.0, 0.0, 0.05}};
  const TransferFunction tf = m.Make(0.1);
  // Scalar ranges inside one piece (1 - a within a factor 2 on each), both directions, constant, the
  // clamped ends, a piece 1e-3 wide, and opacities from 0 to 0.99.
  const std::vector<std::pair<float, float>> ranges = {
      {0.05f, 0.12f}, {0.12f, 0.05f}, {0.30002f, 0.30012f}, {0.30012f, 0.30002f}, {0.5f, 0.5f},
      {-0.3f, -0.1f}, {1.2f, 1.5f},   {0.62f, 0.64f},     {0.79f, 0.792f},   {0.0f, 0.0f},
      {0.9f, 0.95f},  {0.45f, 0.55f}};
  int vector_lanes = 0, scalar_lanes = 0;
  double worst = 0;
  for (const auto& [sf, sb] : ranges) {
    TfPiece piece;
    ASSERT_TRUE(tf.PieceOn(std::min(sf, sb), std::max(sf, sb), &piece)) << sf << " " << sb;
    for (double scale : {1e-6, 1e-4, 1e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0}) {
      alignas(32) float f[8], b[8], len[8], rgba[4][8];
      LaneSegments(sf, sb, scale, f, b, len);
      const uint32_t rest = SegmentIntegral8Call(piece, f, b, len, 0xffu, rgba);
      for (int l = 0; l < 8; ++l) {
        const Rgba scalar = tf.Integrate(f[l], b[l], len[l]);
        if (rest >> l & 1) {
          ++scalar_lanes;
          EXPECT_GT(-std::log1p(-double(scalar[3])), 0.99) << "a thin lane was handed back";
          for (int c = 0; c < 4; ++c) EXPECT_EQ(rgba[c][l], 0.0f);
          continue;
        }
        ++vector_lanes;
        const std::array<double, 5> want = Reference(m, f[l], b[l], len[l]);
        EXPECT_LE(want[4], 1 + 1e-4) << "a thick lane was computed";
        for (int c = 0; c < 4; ++c) {
          worst = std::max(worst, std::abs(rgba[c][l] - want[c]));
          EXPECT_NEAR(rgba[c][l], want[c], 1e-5)
              << "s " << f[l] << " -> " << b[l] << ", length " << len[l] << ", channel " << c;
          EXPECT_NEAR(rgba[c][l], scalar[c], 1e-5);
        }
      }
    }
  }
  std::printf("[ info ] vector path: %d lanes within %.3g of the quadrature; %d thick lanes "
              "left to Integrate\n",
              vector_lanes, worst, scalar_lanes);
  EXPECT_GT(vector_lanes, 500);
  EXPECT_GT(scalar_lanes, 0);
  // Masked-off lanes are zero.
  TfPiece piece;
  ASSERT_TRUE(tf.PieceOn(0.5, 0.55, &piece));
  alignas(32) float f[8], b[8], len[8], rgba[4][8];
  for (int l = 0; l < 8; ++l) f[l] = 0.5f, b[l] = 0.55f, len[l] = 0.01f;
  EXPECT_EQ(SegmentIntegral8Call(piece, f, b, len, 0x5u, rgba), 0u);
  EXPECT_GT(rgba[3][0], 0.0f);
  EXPECT_EQ(rgba[3][1], 0.0f);
  EXPECT_GT(rgba[3][2], 0.0f);
  EXPECT_EQ(rgba[0][7], 0.0f);
}

// SegmentIntegral8 on pieces of constant opacity and changing colour (the plateaus of
// peaks presets, constant:A opacities): its closed form for int T du there, against the
// quadrature and the scalar Integrate, and mixed with a sloped piece in one call.
TEST(TransferFunctionIntegrate, VectorPathConstantOpacityPieces) {
  ModelTf m;
  m.s = {0.0, 0.4, 0.6, 1.0};
  m.rgba = {{0.0, 0.2, 1.0, 0.3}, {1.0, 0.0, 0.3, 0.3}, {0.2, 1.0, 0.0, 0.95}, {1.0, 1.0, 0.0, 0.95}};
  const TransferFunction tf = m.Make(0.1);
  int flat_lanes = 0;
  double worst = 0;
  const std::vector<std::pair<float, float>> ranges = {
      {0.05f, 0.35f}, {0.35f, 0.05f}, {0.2f, 0.2f}, {0.7f, 0.9f}, {0.95f, 0.61f}, {0.1f, 0.1001f}};
  for (const auto& [sf, sb] : ranges) {
    TfPiece piece;
    ASSERT_TRUE(tf.PieceOn(std::min(sf, sb), std::max(sf, sb), &piece)) << sf << " " << sb;
    EXPECT_EQ(piece.db, 0.0f);
    for (double scale : {1e-6, 1e-3, 1e-2, 0.03, 0.1, 0.3, 1.0}) {
      alignas(32) float f[8], b[8], len[8], rgba[4][8];
      LaneSegments(sf, sb, scale, f, b, len);
      const uint32_t rest = SegmentIntegral8Call(piece, f, b, len, 0xffu, rgba);
      for (int l = 0; l < 8; ++l) {
        if (rest >> l & 1) continue;
        flat_lanes += f[l] != b[l];
        const std::array<double, 5> want = Reference(m, f[l], b[l], len[l]);
        const Rgba scalar = tf.Integrate(f[l], b[l], len[l]);
        for (int c = 0; c < 4; ++c) {
          worst = std::max(worst, std::abs(rgba[c][l] - want[c]));
          EXPECT_NEAR(rgba[c][l], want[c], 1e-5)
              << "s " << f[l] << " -> " << b[l] << ", length " << len[l] << ", channel " << c;
          EXPECT_NEAR(rgba[c][l], scalar[c], 1e-5);
        }
      }
    }
  }
  std::printf("[ info ] constant-opacity pieces: %d lanes with changing colour within %.3g\n",
              flat_lanes, worst);
  EXPECT_GT(flat_lanes, 150);
}

// The factor-2 rule belongs to the part integrated, not to the piece: one sloped piece with
// 1 - a from 1 to 0.05 (b halves at s = 0.526, 0.789, 0.921, 0.987, where earlier versions
// put breakpoints). Parts crossing such a point with b within a factor 2 are integrated
// whole (the vector path takes them); parts whose b varies more are split by Integrate
// (and handed back by SegmentIntegral8); all within the quadrature's bounds.
TEST(TransferFunctionIntegrate, PartsAcrossHalvingPoints) {
  ModelTf m;
  m.s = {0.0, 1.0};
  m.rgba = {{0.0, 0.3, 1.0, 0.0}, {1.0, 0.8, 0.0, 0.95}};
  const TransferFunction tf = m.Make(0.1);
  TfPiece piece;
  ASSERT_TRUE(tf.PieceOn(0.0, 1.0, &piece));  // one piece: no breakpoints added
  auto b_at = [&](double s) { return 1 - 0.95 * s; };
  // {front, back, whether b varies by more than a factor 2}
  const std::vector<std::tuple<float, float, bool>> parts = {
      {0.45f, 0.6f, false}, {0.6f, 0.45f, false}, {0.75f, 0.82f, false}, {0.9f, 0.93f, false},
      {0.3f, 0.85f, true},  {0.85f, 0.3f, true},  {0.0f, 1.0f, true},    {0.98f, 0.5f, true}};
  int whole = 0, handed_back = 0;
  double worst_scalar = 0, worst_vector = 0;
  for (const auto& [sf, sb, steep] : parts) {
    const double ratio = std::max(b_at(sf), b_at(sb)) / std::min(b_at(sf), b_at(sb));
    EXPECT_EQ(ratio > 2, steep) << sf << " " << sb;
    for (double len : {1e-3, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0}) {
      const std::array<double, 5> want = Reference(m, sf, sb, float(len));
      const Rgba got = tf.Integrate(sf, sb, float(len));
      for (int c = 0; c < 4; ++c) {
        worst_scalar = std::max(worst_scalar, std::abs(got[c] - want[c]));
        EXPECT_NEAR(got[c], want[c], 1e-6) << sf << " -> " << sb << ", length " << len;
      }
      // The same part in every lane of the vector path.
      alignas(32) float f[8], b[8], l8[8], rgba[4][8];
      for (int l = 0; l < 8; ++l) f[l] = sf, b[l] = sb, l8[l] = float(len);
      const uint32_t rest = SegmentIntegral8Call(piece, f, b, l8, 0xffu, rgba);
      if (steep) {
        EXPECT_EQ(rest, 0xffu) << "a part with b varying by more than 2 was computed";
      }
      if (rest == 0) {
        ++whole;
        for (int c = 0; c < 4; ++c) {
          worst_vector = std::max(worst_vector, std::abs(rgba[c][0] - want[c]));
          EXPECT_NEAR(rgba[c][0], want[c], 1e-5) << sf << " -> " << sb << ", length " << len;
          EXPECT_NEAR(rgba[c][0], got[c], 1e-5);
        }
      } else {
        ++handed_back;
        for (int c = 0; c < 4; ++c) EXPECT_EQ(rgba[c][0], 0.0f);
      }
    }
  }
  std::printf("[ info ] parts across halving points: scalar within %.3g, %d vector parts within "
              "%.3g, %d handed back\n",
              worst_scalar, whole, worst_vector, handed_back);
  EXPECT_GE(whole, 10);  // thin parts with b within a factor 2 go through the vector path
}

TEST(TransferFunction, PieceOnAndZeroOpacityOn) {
  TransferFunctionSpec spec;
  // Zero opacity below 0.2 and from 0.8 on, a peak at 0.5.
  spec.points = {{0.0, {1, 0, 0, 0}},
                 {0.2, {1, 0, 0, 0}},
                 {0.5, {0, 1, 0, 0.5f}},
                 {0.8, {0, 0, 1, 0}},
                 {1.0, {0, 0, 1, 0}}};
  const TransferFunction tf = TransferFunction::Create(spec, 0, 10, 1).value();
  EXPECT_TRUE(tf.ZeroOpacityOn(-5, 2));   // below the range and up to the rise
  EXPECT_TRUE(tf.ZeroOpacityOn(2, 2));    // the rise's foot itself
  EXPECT_FALSE(tf.ZeroOpacityOn(2, 2.0001));
  EXPECT_FALSE(tf.ZeroOpacityOn(1.9, 2.1));
  EXPECT_FALSE(tf.ZeroOpacityOn(5, 5));
  EXPECT_FALSE(tf.ZeroOpacityOn(7.9, 8));
  EXPECT_TRUE(tf.ZeroOpacityOn(8, 8));
  EXPECT_TRUE(tf.ZeroOpacityOn(8, 1e30));
  EXPECT_FALSE(tf.ZeroOpacityOn(1, 9));  // spans the peak
  EXPECT_FALSE(tf.ZeroOpacityOn(std::nan(""), 1));
  EXPECT_FALSE(tf.ZeroOpacityOn(3, 1));
  // A model whose opacity is never zero, one that is zero everywhere.
  TransferFunctionSpec solid = spec;
  for (TfPoint& p : solid.points) p.rgba[3] = 1e-7f;
  EXPECT_FALSE(TransferFunction::Create(solid, 0, 10, 1).value().ZeroOpacityOn(0, 1));
  TransferFunctionSpec clear = spec;
  for (TfPoint& p : clear.points) p.rgba[3] = 0;
  EXPECT_TRUE(TransferFunction::Create(clear, 0, 10, 1).value().ZeroOpacityOn(-1e9, 1e9));

  TfPiece piece;
  ASSERT_TRUE(tf.PieceOn(3, 4, &piece));  // inside [2, 5] (no refinement: 1 - a >= 0.5)
  EXPECT_DOUBLE_EQ(piece.x0, 2);
  EXPECT_NEAR(piece.inv_dx, 1.0 / 3, 1e-15);
  EXPECT_FLOAT_EQ(piece.b0, 1);
  EXPECT_FLOAT_EQ(piece.db, -0.5f);
  EXPECT_FALSE(piece.constant_colour);
  EXPECT_FALSE(tf.PieceOn(4, 6, &piece));  // crosses the control point at 5
  ASSERT_TRUE(tf.PieceOn(12, 13, &piece));  // beyond the end: constant
  EXPECT_EQ(piece.inv_dx, 0);
  EXPECT_TRUE(piece.constant_colour);
  EXPECT_FLOAT_EQ(piece.c0[2], 1);
  EXPECT_FALSE(tf.PieceOn(std::nan(""), 1, &piece));
  // The pieces a range spans, with the breakpoints between them.
  TfPiece pieces[4];
  double breaks[4];
  ASSERT_EQ(tf.PiecesOn(1, 9, pieces, breaks, 4), 4);
  EXPECT_DOUBLE_EQ(breaks[0], 2);
  EXPECT_DOUBLE_EQ(breaks[1], 5);
  EXPECT_DOUBLE_EQ(breaks[2], 8);
  EXPECT_DOUBLE_EQ(pieces[0].x0, 0);  // [0, 2]: zero opacity, b 1
  EXPECT_FLOAT_EQ(pieces[0].b0, 1);
  EXPECT_DOUBLE_EQ(pieces[1].x0, 2);
  EXPECT_DOUBLE_EQ(pieces[2].x0, 5);
  EXPECT_EQ(tf.PiecesOn(1, 9, pieces, breaks, 3), 0);  // more than 3
  EXPECT_EQ(tf.PiecesOn(3, 4, pieces, breaks, 4), 1);
  EXPECT_EQ(tf.PiecesOn(2, 5, pieces, breaks, 4), 1);  // closed at both ends
  EXPECT_EQ(tf.PiecesOn(std::nan(""), 5, pieces, breaks, 4), 0);
}

TEST(TransferFunctionEvaluate, IsTheModelAtAPoint) {
  TransferFunctionSpec spec;
  spec.points = {{0, {1, 0, 0, 0}}, {0.5, {0, 1, 0, 0.5f}}, {1, {0, 0, 1, 1}}};
  spec.unit_length = 2;
  const TransferFunction tf = TransferFunction::Create(spec, 10, 20, 1).value();
  const TfSample mid = tf.Evaluate(15);
  EXPECT_DOUBLE_EQ(mid.rgb[1], 1);
  EXPECT_NEAR(mid.sigma, -std::log(0.5) / 2, 1e-15);
  const TfSample q = tf.Evaluate(12.5);
  EXPECT_NEAR(q.rgb[0], 0.5, 1e-15);
  EXPECT_NEAR(q.sigma, -std::log(1 - 0.25) / 2, 1e-15);
  EXPECT_NEAR(tf.Evaluate(5).rgb[0], 1, 0);  // the ends hold
  EXPECT_EQ(tf.Evaluate(5).sigma, 0);
  EXPECT_NEAR(tf.Evaluate(30).sigma, -std::log(1e-6) / 2, 1e-9);  // opacity 1 clamped
  EXPECT_NEAR(tf.Evaluate(30).rgb[2], 1, 0);
}

}  // namespace
}  // namespace xmpvo
