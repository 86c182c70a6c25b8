#include "report/chart.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace lumiere {
namespace {

const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};

std::string Number(double v) {
  char text[32];
  if (v >= 1e-3 && v < 1e5)
    std::snprintf(text, sizeof text, "%g", v);
  else {
    const int exponent = int(std::floor(std::log10(v) + 1e-9));
    std::snprintf(text, sizeof text, "%ge%d", std::round(v / std::pow(10.0, exponent) * 100) / 100, exponent);
  }
  return text;
}

// An axis over [lo, hi], each a 1, 2 or 5 times a power of ten, covering the values.
struct Axis {
  double lo = 1, hi = 10;
  static double Step(int decade, int k) { return std::pow(10.0, decade) * (k == 0 ? 1 : k == 1 ? 2 : 5); }
  static Axis Covering(double min, double max) {
    Axis a;
    const int d_min = int(std::floor(std::log10(min) + 1e-9)),
              d_max = int(std::floor(std::log10(max) - 1e-9));
    a.lo = Step(d_min, 0);
    for (int k = 2; k >= 0; --k)
      if (Step(d_min, k) <= min * (1 + 1e-9)) {
        a.lo = Step(d_min, k);
        break;
      }
    a.hi = Step(d_max + 1, 0);
    for (int k = 0; k < 3; ++k)
      if (Step(d_max, k) >= max * (1 - 1e-9)) {
        a.hi = Step(d_max, k);
        break;
      }
    if (a.hi <= a.lo * (1 + 1e-9)) a.lo /= 2, a.hi *= 2;
    return a;
  }
  double Decades() const { return std::log10(hi / lo); }
  // 0 at lo, 1 at hi.
  double Fraction(double v) const { return std::log10(v / lo) / Decades(); }
  // Tick values within the axis: 1, 2, 5 per decade over at most 3 decades, else decades.
  std::vector<double> Ticks() const {
    std::vector<double> t;
    for (int d = int(std::floor(std::log10(lo) + 1e-9)); d <= int(std::ceil(std::log10(hi) - 1e-9)); ++d)
      for (int k = 0; k < (Decades() <= 3 ? 3 : 1); ++k) {
        const double v = Step(d, k);
        if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) t.push_back(v);
      }
    return t;
  }
  // Whether the tick gets a label: all on narrow axes, else decades (every
  // k-th on wide ranges) and the ends.
  bool Labelled(double v) const {
    if (Decades() <= 1.5) return true;
    const bool end = std::abs(std::log10(v / lo)) < 1e-9 || std::abs(std::log10(v / hi)) < 1e-9;
    const double l = std::log10(v);
    if (std::abs(l - std::round(l)) > 1e-9) return end;
    const int step = int(Decades() + 7) / 8;
    return end || int(std::lround(l)) % std::max(step, 1) == 0;
  }
};

bool Usable(double x, double y) { return std::isfinite(x) && std::isfinite(y) && x > 0 && y > 0; }

}  // namespace

std::string EscapeXml(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '"')
      out += "&quot;";
    else if (c == '\'')
      out += "&apos;";
    else
      out += c;
  }
  return out;
}

PowerFit FitPowerLaw(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<double> lx, ly;
  for (size_t i = 0; i < std::min(x.size(), y.size()); ++i)
    if (Usable(x[i], y[i])) lx.push_back(std::log10(x[i])), ly.push_back(std::log10(y[i]));
  PowerFit fit;
  const auto [lo, hi] = std::minmax_element(lx.begin(), lx.end());
  if (lx.size() < 2 || *hi - *lo < 1e-12) {
    fit.slope = std::numeric_limits<double>::quiet_NaN();
    return fit;
  }
  // Least squares on [log10 x, 1] (slope, intercept).
  Eigen::MatrixXd a(lx.size(), 2);
  Eigen::VectorXd b(lx.size());
  for (size_t i = 0; i < lx.size(); ++i) {
    a.row(i) << lx[i], 1.0;
    b[i] = ly[i];
  }
  const Eigen::Vector2d s = a.colPivHouseholderQr().solve(b);
  fit.slope = s[0];
  fit.intercept = s[1];
  return fit;
}

std::string LogLogSvg(const Chart& chart) {
  double x_min = std::numeric_limits<double>::infinity(), x_max = 0;
  double y_min = std::numeric_limits<double>::infinity(), y_max = 0;
  for (const ChartSeries& s : chart.series)
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i)
      if (Usable(s.x[i], s.y[i])) {
        x_min = std::min(x_min, s.x[i]), x_max = std::max(x_max, s.x[i]);
        y_min = std::min(y_min, s.y[i]), y_max = std::max(y_max, s.y[i]);
      }
  if (!(x_max > 0)) x_min = y_min = 1, x_max = y_max = 10;  // no points: an empty frame
  for (const auto& [x, label] : chart.x_marks)
    if (x > 0 && std::isfinite(x)) x_min = std::min(x_min, x), x_max = std::max(x_max, x);
  const Axis ax = Axis::Covering(x_min, x_max), ay = Axis::Covering(y_min, y_max);

  const double legend_width = 250;
  const double left = 72, right = legend_width + 16, top = 36 + 15 * chart.notes.size(), bottom = 48;
  const double w = chart.width, h = chart.height;
  const double plot_w = w - left - right, plot_h = h - top - bottom;
  auto X = [&](double v) { return left + ax.Fraction(v) * plot_w; };
  auto Y = [&](double v) { return top + (1 - ay.Fraction(v)) * plot_h; };

  std::ostringstream out;
  out.precision(5);
  out << "<svg xmlns='http://www.w3.org/2000/svg' width='" << w << "' height='" << h << "' viewBox='0 0 " << w
      << " " << h << "' font-family='sans-serif' font-size='12'>\n";
  out << "<rect width='100%' height='100%' fill='white'/>\n";
  out << "<text x='" << left << "' y='20' font-size='14' font-weight='bold'>" << EscapeXml(chart.title)
      << "</text>\n";
  for (size_t i = 0; i < chart.notes.size(); ++i)
    out << "<text x='" << left << "' y='" << 36 + 15 * i << "' fill='#555'>" << EscapeXml(chart.notes[i])
        << "</text>\n";
  // Grid, ticks and their labels.
  for (double t : ax.Ticks()) {
    const bool major = ax.Labelled(t);
    out << "<line x1='" << X(t) << "' x2='" << X(t) << "' y1='" << top << "' y2='" << top + plot_h
        << "' stroke='" << (major ? "#ccc" : "#eee") << "'/>\n";
    if (major)
      out << "<text x='" << X(t) << "' y='" << top + plot_h + 16 << "' text-anchor='middle'>" << Number(t)
          << "</text>\n";
  }
  for (double t : ay.Ticks()) {
    const bool major = ay.Labelled(t);
    out << "<line x1='" << left << "' x2='" << left + plot_w << "' y1='" << Y(t) << "' y2='" << Y(t)
        << "' stroke='" << (major ? "#ccc" : "#eee") << "'/>\n";
    if (major)
      out << "<text x='" << left - 6 << "' y='" << Y(t) + 4 << "' text-anchor='end'>" << Number(t)
          << "</text>\n";
  }
  out << "<rect x='" << left << "' y='" << top << "' width='" << plot_w << "' height='" << plot_h
      << "' fill='none' stroke='#333'/>\n";
  out << "<text x='" << left + plot_w / 2 << "' y='" << h - 10 << "' text-anchor='middle'>"
      << EscapeXml(chart.x_label) << "</text>\n";
  out << "<text transform='translate(16 " << top + plot_h / 2 << ") rotate(-90)' text-anchor='middle'>"
      << EscapeXml(chart.y_label) << "</text>\n";

  for (size_t k = 0; k < chart.x_marks.size(); ++k) {
    const auto& [x, label] = chart.x_marks[k];
    if (!(x > 0 && std::isfinite(x))) continue;
    out << "<line x1='" << X(x) << "' x2='" << X(x) << "' y1='" << top << "' y2='" << top + plot_h
        << "' stroke='#555' stroke-dasharray='3 3'/>\n";
    out << "<text x='" << X(x) + 4 << "' y='" << top + 14 + 14 * k << "' fill='#555'>" << EscapeXml(label)
        << "</text>\n";
  }
  // Series, then the legend beside the plot.
  for (size_t k = 0; k < chart.series.size(); ++k) {
    const ChartSeries& s = chart.series[k];
    const char* colour = kColours[k % std::size(kColours)];
    std::vector<std::pair<double, double>> points;
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i)
      if (Usable(s.x[i], s.y[i])) points.emplace_back(X(s.x[i]), Y(s.y[i]));
    if (s.line && points.size() > 1) {
      out << "<polyline fill='none' stroke='" << colour << "' stroke-width='1.8' points='";
      for (const auto& [px, py] : points) out << px << "," << py << " ";
      out << "'/>\n";
    }
    for (const auto& [px, py] : points)
      out << "<circle cx='" << px << "' cy='" << py << "' r='3' fill='" << colour << "'/>\n";
    std::string label = s.name;
    if (s.show_slope) {
      const PowerFit fit = FitPowerLaw(s.x, s.y);
      char text[48];
      std::snprintf(text, sizeof text, " (slope %.2f)", fit.slope);
      label += text;
      if (std::isfinite(fit.slope)) {
        double lo = std::numeric_limits<double>::infinity(), hi = 0;
        for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i)
          if (Usable(s.x[i], s.y[i])) lo = std::min(lo, s.x[i]), hi = std::max(hi, s.x[i]);
        auto fitted = [&](double x) { return std::pow(10.0, fit.intercept + fit.slope * std::log10(x)); };
        out << "<line x1='" << X(lo) << "' y1='" << Y(fitted(lo)) << "' x2='" << X(hi) << "' y2='"
            << Y(fitted(hi)) << "' stroke='" << colour << "' stroke-dasharray='5 4' stroke-width='1'/>\n";
      }
    }
    const double ly = top + 8 + 18 * k, lx = w - legend_width;
    out << "<line x1='" << lx << "' x2='" << lx + 18 << "' y1='" << ly << "' y2='" << ly << "' stroke='"
        << colour << "' stroke-width='" << (s.line ? 1.8 : 0) << "'/><circle cx='" << lx + 9 << "' cy='" << ly
        << "' r='3' fill='" << colour << "'/>\n";
    out << "<text x='" << lx + 24 << "' y='" << ly + 4 << "'>" << EscapeXml(label) << "</text>\n";
  }
  out << "</svg>\n";
  return out.str();
}

}  // namespace lumiere
