// The log-log chart: the fitted power law against exact powers, and the SVG's
// content (every series, escaped text, only positive points drawn).
#include "report/chart.h"

#include <gtest/gtest.h>

#include <cmath>

namespace lumiere {
namespace {

TEST(FitPowerLaw, RecoversAnExactPowerLaw) {
  std::vector<double> x, y;
  for (double v : {10.0, 30.0, 100.0, 1000.0}) x.push_back(v), y.push_back(3e-4 * v * v);
  const PowerFit fit = FitPowerLaw(x, y);
  EXPECT_NEAR(fit.slope, 2.0, 1e-12);
  EXPECT_NEAR(fit.intercept, std::log10(3e-4), 1e-12);
}

TEST(FitPowerLaw, IgnoresNonPositivePointsAndNeedsTwoDistinctX) {
  const PowerFit fit = FitPowerLaw({1, 10, 100, -5, 0}, {2, 20, 200, 7, 1});
  EXPECT_NEAR(fit.slope, 1.0, 1e-12);
  EXPECT_TRUE(std::isnan(FitPowerLaw({4, 4}, {1, 2}).slope));
  EXPECT_TRUE(std::isnan(FitPowerLaw({4}, {1}).slope));
}

TEST(LogLogSvg, DrawsEverySeriesWithItsSlopeAndEscapesText) {
  Chart chart;
  chart.title = "time <vs> size & more";
  chart.x_label = "elements";
  chart.y_label = "seconds";
  chart.series.push_back({"quadratic", {100, 200, 400}, {0.01, 0.04, 0.16}, true, true});
  chart.series.push_back({"scatter", {150, 300, 0}, {0.5, 0.2, 0.1}, false, false});
  chart.x_marks = {{1000, "baseline"}};  // beyond the points: the axis reaches it
  const std::string svg = LogLogSvg(chart);
  EXPECT_NE(svg.find(">baseline<"), std::string::npos);
  EXPECT_NE(svg.find(">1000<"), std::string::npos);
  EXPECT_EQ(svg.rfind("<svg ", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("time &lt;vs&gt; size &amp; more"), std::string::npos);
  EXPECT_NE(svg.find("quadratic (slope 2.00)"), std::string::npos);
  EXPECT_NE(svg.find(">scatter<"), std::string::npos);
  EXPECT_EQ(svg.find("<script"), std::string::npos);
  // 3 + 2 drawn points and a marker per legend entry; the point at x = 0 is left out.
  size_t circles = 0;
  for (size_t at = svg.find("<circle"); at != std::string::npos; at = svg.find("<circle", at + 1)) ++circles;
  EXPECT_EQ(circles, 7u);
  // One polyline: the scatter has none.
  EXPECT_EQ(svg.find("<polyline"), svg.rfind("<polyline"));
}

}  // namespace
}  // namespace lumiere
