// SPDX-License-Identifier: Apache-2.0
// A small SVG writer for the benchmark charts: small multiples (one panel per mesh) of
// points with a horizontal spread bar, x on a log axis (time per frame), y linear from 0
// or log with a line for 0 (share of violating rays, image error), one marker style per series with a legend.
// Plain SVG 1.1 text, no scripts or external fonts, so it renders on GitHub and in
// browsers; deterministic for the same input.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace xmpvo {

struct ChartSeries {
  std::string name;
  std::string colour;  // any SVG colour, e.g. "#1f77b4"
  int shape = 0;       // 0 circle, 1 square, 2 triangle up, 3 diamond, 4 triangle down,
                       // 5 cross, 6 plus, 7 star
};

// The series' style for index i: 10 distinct colours, 8 shapes.
ChartSeries SeriesStyle(size_t index, std::string name);

struct ChartPoint {
  size_t series = 0;
  double x = 0, x_lo = 0, x_hi = 0;  // x_lo <= x <= x_hi: the bar; all > 0 (log axis)
  double y = 0;                      // >= 0
};

struct ChartPanel {
  std::string title;
  std::vector<ChartPoint> points;
};

struct ChartSpec {
  std::string title;
  std::string subtitle;  // e.g. the machine and the load
  std::string x_label, y_label;
  bool y_percent = false;  // y is a share in [0, 1], labelled in %
  // y on a log axis of whole decades (the errors of exact and approximate methods are
  // decades apart); y == 0 sits on its own line labelled 0 under the lowest decade.
  bool y_log = false;
  std::vector<ChartSeries> series;
  std::vector<ChartPanel> panels;
  int columns = 3;
  std::string footnote;
};

// The whole SVG document. Points with a non-positive or non-finite x, or a non-finite y,
// are left out (and counted in a note under the chart).
std::string RenderSvgChart(const ChartSpec& spec);

// Tick positions of a log axis covering [lo, hi] (lo > 0): whole decades, plus 2 and 5
// times them when the axis spans at most two decades. Exposed for tests.
std::vector<double> LogTicks(double lo, double hi);
// A "nice" upper end >= v for a linear axis from 0 (1, 2, 2.5 or 5 times a power of ten).
double NiceCeiling(double v);

}  // namespace xmpvo
