// SPDX-License-Identifier: Apache-2.0
#include "jobs/bench/svg_chart.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace xmpvo {
namespace {

constexpr double kPanelW = 330, kPanelH = 240;
constexpr double kLeft = 64, kRight = 14, kTop = 36, kBottom = 46;  // plot area inside a panel
constexpr double kLegendEntryW = 150, kLegendRowH = 18;
constexpr double kMarker = 5;

std::string Esc(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '"')
      out += "&quot;";
    else
      out += c;
  }
  return out;
}

std::string F(double v) {  // coordinates: 2 decimals are plenty and keep files small
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

std::string Label(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// The 1-2-5 value at or below (down) or at or above (up) v > 0.
double Round125(double v, bool up) {
  const double decade = std::pow(10.0, std::floor(std::log10(v)));
  static constexpr double kSteps[] = {1, 2, 5, 10};
  if (up) {
    for (double s : kSteps)
      if (s * decade >= v * (1 - 1e-12)) return s * decade;
    return 10 * decade;
  }
  for (int i = 3; i >= 0; --i)
    if (kSteps[i] * decade <= v * (1 + 1e-12)) return kSteps[i] * decade;
  return decade;
}

void Marker(std::ostringstream& s, const ChartSeries& st, double x, double y) {
  const double r = kMarker;
  const std::string fill = " fill=\"" + st.colour + "\" stroke=\"#222\" stroke-width=\"0.8\"";
  const std::string line = " fill=\"none\" stroke=\"" + st.colour + "\" stroke-width=\"2.2\"";
  auto poly = [&](std::initializer_list<std::pair<double, double>> pts) {
    s << "<polygon points=\"";
    for (const auto& [dx, dy] : pts) s << F(x + dx) << "," << F(y + dy) << " ";
    s << "\"" << fill << "/>";
  };
  switch (st.shape % 8) {
    case 0:
      s << "<circle cx=\"" << F(x) << "\" cy=\"" << F(y) << "\" r=\"" << F(r) << "\"" << fill
        << "/>";
      break;
    case 1:
      s << "<rect x=\"" << F(x - r * 0.9) << "\" y=\"" << F(y - r * 0.9) << "\" width=\""
        << F(1.8 * r) << "\" height=\"" << F(1.8 * r) << "\"" << fill << "/>";
      break;
    case 2:
      poly({{0, -r * 1.15}, {r, r * 0.8}, {-r, r * 0.8}});
      break;
    case 3:
      poly({{0, -r * 1.2}, {r, 0}, {0, r * 1.2}, {-r, 0}});
      break;
    case 4:
      poly({{0, r * 1.15}, {r, -r * 0.8}, {-r, -r * 0.8}});
      break;
    case 5:
      s << "<path d=\"M" << F(x - r) << " " << F(y - r) << "L" << F(x + r) << " " << F(y + r) << "M"
        << F(x - r) << " " << F(y + r) << "L" << F(x + r) << " " << F(y - r) << "\"" << line
        << "/>";
      break;
    case 6:
      s << "<path d=\"M" << F(x - r) << " " << F(y) << "L" << F(x + r) << " " << F(y) << "M" << F(x)
        << " " << F(y - r) << "L" << F(x) << " " << F(y + r) << "\"" << line << "/>";
      break;
    default: {
      s << "<polygon points=\"";
      for (int i = 0; i < 10; ++i) {
        const double a = M_PI * i / 5 - M_PI / 2, rr = i % 2 ? 0.45 * r : 1.25 * r;
        s << F(x + rr * std::cos(a)) << "," << F(y + rr * std::sin(a)) << " ";
      }
      s << "\"" << fill << "/>";
    }
  }
}

bool Usable(const ChartPoint& p) {
  return std::isfinite(p.x) && std::isfinite(p.x_lo) && std::isfinite(p.x_hi) && p.x > 0 &&
         p.x_lo > 0 && p.x_hi > 0 && std::isfinite(p.y);
}

// Words of `text` in lines of at most `width` characters.
std::vector<std::string> Wrap(const std::string& text, size_t width) {
  std::vector<std::string> lines;
  std::string line, word;
  std::istringstream in(text);
  while (in >> word) {
    if (!line.empty() && line.size() + 1 + word.size() > width) {
      lines.push_back(line);
      line.clear();
    }
    if (!line.empty()) line += ' ';
    line += word;
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

}  // namespace

ChartSeries SeriesStyle(size_t index, std::string name) {
  static const char* kColours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                   "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  ChartSeries s;
  s.name = std::move(name);
  s.colour = kColours[index % 10];
  s.shape = int(index % 8);
  return s;
}

std::vector<double> LogTicks(double lo, double hi) {
  std::vector<double> out;
  if (!(lo > 0) || !(hi >= lo)) return out;
  const bool fine = hi / lo <= 100.0 * (1 + 1e-9);
  for (int e = int(std::floor(std::log10(lo))) - 1; e <= int(std::ceil(std::log10(hi))) + 1; ++e)
    for (double m : {1.0, 2.0, 5.0}) {
      if (!fine && m != 1.0) continue;
      const double v = m * std::pow(10.0, e);
      if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) out.push_back(v);
    }
  return out;
}

double NiceCeiling(double v) {
  if (!(v > 0)) return 1;
  const double decade = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 2.0, 2.5, 5.0})
    if (m * decade >= v * (1 - 1e-12)) return m * decade;
  return 10 * decade;
}

std::string RenderSvgChart(const ChartSpec& spec) {
  const int cols =
      std::max(1, std::min<int>(spec.columns, int(std::max<size_t>(1, spec.panels.size()))));
  const int rows = int((spec.panels.size() + size_t(cols) - 1) / size_t(cols));
  const double width = std::max(cols * kPanelW + 20, 2 * kPanelW + 20);
  const int legend_cols = std::max(1, int((width - 20) / kLegendEntryW));
  const int legend_rows = int((spec.series.size() + size_t(legend_cols) - 1) / size_t(legend_cols));
  // ~6.2 px per character at the 11.5 px font of the subtitle and footnote.
  const size_t chars = size_t((width - 20) / 6.2);
  const std::vector<std::string> title = Wrap(spec.title, size_t((width - 20) / 10.5));
  const std::vector<std::string> subtitle = Wrap(spec.subtitle, chars);
  const double title_h = 21 * double(title.size() - (title.empty() ? 0 : 1));
  const double legend_top = 44 + title_h + 15 * double(subtitle.size());
  const double header = legend_top + legend_rows * kLegendRowH + 8;
  size_t dropped = 0;
  for (const ChartPanel& p : spec.panels)
    for (const ChartPoint& q : p.points) dropped += Usable(q) ? 0 : 1;
  std::string foot = spec.footnote;
  if (dropped) {
    if (!foot.empty()) foot += ' ';
    foot += std::to_string(dropped);
    foot += " points without a finite positive time were left out.";
  }
  const std::vector<std::string> foot_lines = Wrap(foot, chars);
  const double height = header + rows * kPanelH + 10 + 15 * double(foot_lines.size());

  std::ostringstream s;
  s << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << F(width) << "\" height=\""
    << F(height) << "\" viewBox=\"0 0 " << F(width) << " " << F(height)
    << "\" font-family=\"Helvetica, Arial, sans-serif\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  for (size_t i = 0; i < title.size(); ++i)
    s << "<text x=\"10\" y=\"" << F(24 + 21 * double(i))
      << "\" font-size=\"17\" font-weight=\"bold\">" << Esc(title[i]) << "</text>\n";
  for (size_t i = 0; i < subtitle.size(); ++i)
    s << "<text x=\"10\" y=\"" << F(44 + title_h + 15 * double(i))
      << "\" font-size=\"11.5\" fill=\"#444\">" << Esc(subtitle[i]) << "</text>\n";
  for (size_t i = 0; i < spec.series.size(); ++i) {
    const double lx = 10 + double(i % size_t(legend_cols)) * kLegendEntryW;
    const double ly = legend_top + 12 + double(i / size_t(legend_cols)) * kLegendRowH;
    Marker(s, spec.series[i], lx + 8, ly - 4);
    s << "<text x=\"" << F(lx + 20) << "\" y=\"" << F(ly) << "\" font-size=\"12\">"
      << Esc(spec.series[i].name) << "</text>\n";
  }

  for (size_t pi = 0; pi < spec.panels.size(); ++pi) {
    const ChartPanel& panel = spec.panels[pi];
    const double ox = 10 + double(pi % size_t(cols)) * kPanelW;
    const double oy = header + double(pi / size_t(cols)) * kPanelH;
    const double px0 = ox + kLeft, px1 = ox + kPanelW - kRight;
    const double py0 = oy + kTop, py1 = oy + kPanelH - kBottom;  // py1: the y = 0 side
    double xmin = 0, xmax = 0, ymax = 0;
    bool any = false;
    for (const ChartPoint& q : panel.points) {
      if (!Usable(q)) continue;
      xmin = any ? std::min(xmin, std::min(q.x_lo, q.x)) : std::min(q.x_lo, q.x);
      xmax = any ? std::max(xmax, std::max(q.x_hi, q.x)) : std::max(q.x_hi, q.x);
      ymax = any ? std::max(ymax, q.y) : q.y;
      any = true;
    }
    if (!any) xmin = 1, xmax = 10;
    double lo = Round125(xmin, false), hi = Round125(xmax, true);
    if (hi <= lo) hi = Round125(lo * 1.01, true);
    const double top = ymax > 0 ? NiceCeiling(ymax * 1.05) : 0.01;  // all zero: 0 to 1%
    // A little room below 0, so markers at exactly 0 sit clear of the axis.
    const double bottom = -0.04 * top;
    auto X = [&](double x) {
      return px0 +
             (std::log10(x) - std::log10(lo)) / (std::log10(hi) - std::log10(lo)) * (px1 - px0);
    };
    // Log y: decades e_lo..e_hi from the smallest positive y to the largest, above a band
    // for y == 0 at the bottom.
    int e_lo = spec.y_percent ? -4 : -8, e_hi = spec.y_percent ? -2 : -6;
    if (spec.y_log) {
      double ypos = 0;
      for (const ChartPoint& q : panel.points)
        if (Usable(q) && q.y > 0) ypos = ypos > 0 ? std::min(ypos, q.y) : q.y;
      if (ypos > 0) {
        e_lo = int(std::floor(std::log10(ypos) + 1e-9));
        e_hi = std::max(e_lo + 1, int(std::ceil(std::log10(ymax) - 1e-9)));
      }
    }
    const double zero_y = py1 - 7, log_y0 = py1 - 22;  // the 0 line; the lowest decade
    auto Y = [&](double y) {
      if (!spec.y_log) return py1 - (y - bottom) / (top - bottom) * (py1 - py0);
      if (!(y > 0)) return zero_y;
      return log_y0 - (std::log10(y) - e_lo) / double(e_hi - e_lo) * (log_y0 - py0);
    };

    s << "<g>\n<text x=\"" << F(0.5 * (px0 + px1)) << "\" y=\"" << F(oy + 18)
      << "\" font-size=\"12.5\" font-weight=\"bold\" text-anchor=\"middle\">" << Esc(panel.title)
      << "</text>\n";
    s << "<rect x=\"" << F(px0) << "\" y=\"" << F(py0) << "\" width=\"" << F(px1 - px0)
      << "\" height=\"" << F(py1 - py0) << "\" fill=\"#fafafa\" stroke=\"#888\"/>\n";
    // x ticks: labelled 1-2-5 values; unlabelled minor ticks at the other integers.
    const std::vector<double> xt = LogTicks(lo, hi);
    for (int e = int(std::floor(std::log10(lo))); e <= int(std::ceil(std::log10(hi))); ++e)
      for (int m = 1; m <= 9; ++m) {
        const double v = m * std::pow(10.0, e);
        if (v < lo * (1 - 1e-9) || v > hi * (1 + 1e-9)) continue;
        const bool major = std::find_if(xt.begin(), xt.end(), [&](double t) {
                             return std::abs(t - v) <= 1e-9 * v;
                           }) != xt.end();
        s << "<line x1=\"" << F(X(v)) << "\" y1=\"" << F(py0) << "\" x2=\"" << F(X(v)) << "\" y2=\""
          << F(py1) << "\" stroke=\"" << (major ? "#ddd" : "#f0f0f0") << "\"/>";
        s << "<line x1=\"" << F(X(v)) << "\" y1=\"" << F(py1) << "\" x2=\"" << F(X(v)) << "\" y2=\""
          << F(py1 + (major ? 5 : 3)) << "\" stroke=\"#555\"/>";
        if (major)
          s << "<text x=\"" << F(X(v)) << "\" y=\"" << F(py1 + 17)
            << "\" font-size=\"10.5\" text-anchor=\"middle\">" << Label(v) << "</text>";
      }
    s << "\n";
    if (spec.y_log) {
      const int step = e_hi - e_lo > 7 ? 2 : 1;  // at most ~8 labels in a panel
      for (int e = e_lo; e <= e_hi; ++e) {
        const double v = std::pow(10.0, e);
        s << "<line x1=\"" << F(px0) << "\" y1=\"" << F(Y(v)) << "\" x2=\"" << F(px1)
          << "\" y2=\"" << F(Y(v)) << "\" stroke=\"#e4e4e4\"/>";
        s << "<line x1=\"" << F(px0 - 5) << "\" y1=\"" << F(Y(v)) << "\" x2=\"" << F(px0)
          << "\" y2=\"" << F(Y(v)) << "\" stroke=\"#555\"/>";
        if ((e - e_lo) % step) continue;
        std::string label;
        if (spec.y_percent)
          label = Label(v * 100) + "%";
        else
          label = e >= -3 && e <= 3 ? Label(v) : "1e" + std::to_string(e);
        s << "<text x=\"" << F(px0 - 8) << "\" y=\"" << F(Y(v) + 3.5)
          << "\" font-size=\"10.5\" text-anchor=\"end\">" << label << "</text>";
      }
      // The 0 band, set off from the log axis by a dashed line.
      s << "<line x1=\"" << F(px0) << "\" y1=\"" << F(0.5 * (zero_y + log_y0)) << "\" x2=\""
        << F(px1) << "\" y2=\"" << F(0.5 * (zero_y + log_y0))
        << "\" stroke=\"#999\" stroke-dasharray=\"3,3\"/>";
      s << "<text x=\"" << F(px0 - 8) << "\" y=\"" << F(zero_y + 3.5)
        << "\" font-size=\"10.5\" text-anchor=\"end\">0</text>";
    }
    // Small or large values: labels in units of 10^e, the factor written above the axis.
    int exponent = 0;
    if (!spec.y_log && !spec.y_percent && (top < 0.01 || top >= 1e4)) {
      exponent = int(std::floor(std::log10(top)));
      s << "<text x=\"" << F(px0) << "\" y=\"" << F(py0 - 5)
        << "\" font-size=\"10.5\" text-anchor=\"middle\">&#215;1e" << exponent << "</text>";
    }
    const double unit = std::pow(10.0, exponent);
    for (int i = 0; i <= 5 && !spec.y_log; ++i) {
      const double v = top * i / 5;
      s << "<line x1=\"" << F(px0) << "\" y1=\"" << F(Y(v)) << "\" x2=\"" << F(px1) << "\" y2=\""
        << F(Y(v)) << "\" stroke=\"" << (i == 0 ? "#999" : "#e4e4e4") << "\"/>";
      s << "<line x1=\"" << F(px0 - 5) << "\" y1=\"" << F(Y(v)) << "\" x2=\"" << F(px0)
        << "\" y2=\"" << F(Y(v)) << "\" stroke=\"#555\"/>";
      s << "<text x=\"" << F(px0 - 8) << "\" y=\"" << F(Y(v) + 3.5)
        << "\" font-size=\"10.5\" text-anchor=\"end\">"
        << (spec.y_percent ? Label(v * 100) + "%" : Label(std::round(v / unit * 1e6) / 1e6))
        << "</text>";
    }
    s << "\n<text x=\"" << F(0.5 * (px0 + px1)) << "\" y=\"" << F(py1 + 34)
      << "\" font-size=\"11\" text-anchor=\"middle\">" << Esc(spec.x_label) << "</text>\n";
    s << "<text transform=\"translate(" << F(ox + 14) << "," << F(0.5 * (py0 + py1))
      << ") rotate(-90)\" font-size=\"11\" text-anchor=\"middle\">" << Esc(spec.y_label)
      << "</text>\n";
    for (const ChartPoint& q : panel.points) {
      if (!Usable(q) || q.series >= spec.series.size()) continue;
      const ChartSeries& st = spec.series[q.series];
      const double y = Y(q.y);
      if (q.x_hi > q.x_lo)
        s << "<path d=\"M" << F(X(q.x_lo)) << " " << F(y - 3) << "v6M" << F(X(q.x_lo)) << " "
          << F(y) << "H" << F(X(q.x_hi)) << "M" << F(X(q.x_hi)) << " " << F(y - 3)
          << "v6\" stroke=\"" << st.colour << "\" stroke-width=\"1.2\" fill=\"none\"/>";
      Marker(s, st, X(q.x), y);
      s << "\n";
    }
    s << "</g>\n";
  }
  for (size_t i = 0; i < foot_lines.size(); ++i)
    s << "<text x=\"10\" y=\"" << F(header + rows * kPanelH + 12 + 15 * double(i))
      << "\" font-size=\"11\" fill=\"#444\">" << Esc(foot_lines[i]) << "</text>\n";
  s << "</svg>\n";
  return s.str();
}

}  // namespace xmpvo
