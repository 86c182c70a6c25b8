// Log-log charts as SVG for the bench command and the benchmark programs:
// several series (lines with markers, or markers alone), axis labels with
// ticks at 1, 2 and 5 per decade (or per decade alone on wide ranges), a
// legend, and each series' fitted power law (the slope of a least-squares
// line through log10 y against log10 x) in the legend when asked for. Axes
// run between 1, 2 or 5 times powers of ten around the data.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace lumiere {

struct ChartSeries {
  std::string name;
  std::vector<double> x, y;  // positive; other points are left out
  bool line = true;          // false: markers only (a scatter)
  bool show_slope = false;   // "name (slope 1.02)" in the legend, and the fitted line dashed
};

struct Chart {
  std::string title;
  std::string x_label, y_label;
  std::vector<ChartSeries> series;
  std::vector<std::string> notes;  // lines under the title (e.g. what is not measured)
  // Vertical dashed lines at x (positive) with a label (e.g. a baseline's time).
  std::vector<std::pair<double, std::string>> x_marks;
  int width = 800, height = 440;  // pixels
};

// The least-squares line log10 y = slope log10 x + intercept through the
// positive points; slope NaN with fewer than two distinct x.
struct PowerFit {
  double slope = 0, intercept = 0;
};
PowerFit FitPowerLaw(const std::vector<double>& x, const std::vector<double>& y);

// Text for SVG and HTML: & < > " ' as entities.
std::string EscapeXml(const std::string& text);

// The chart as a standalone SVG document.
std::string LogLogSvg(const Chart& chart);

}  // namespace lumiere
