#include "report/report.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "core/base/base64.h"
#include "core/base/format.h"
#include "core/base/text_file.h"
#include "core/io/display.h"
#include "report/chart.h"

namespace lumiere {
namespace {

std::string Swatch(const nlohmann::json& rd) {
  auto encode = [](double v) { return int(std::lround(255 * SrgbEncode(v))); };
  std::ostringstream s;
  s << "<span class=swatch style=\"background:rgb(" << encode(rd[0]) << "," << encode(rd[1]) << ","
    << encode(rd[2]) << ")\"></span>";
  return s.str();
}

// 1234567 -> "1,234,567".
std::string Thousands(uint64_t n) {
  std::string digits = std::to_string(n), out;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

// The error a history ends on when the passes do not show it: the final
// synthetic image's (with the specular terms), or an object's under its
// chosen model; drawn as a square after the last pass.
struct FinalError {
  double value = -1;  // < 0: none
  std::string label;  // what it is: "as isotropic"
};

// An inline SVG line chart of an error history over the diffuse passes of
// every round (x: pass 1..n; y: log scale, whole decades): a dashed line
// where each later round begins (each round's passes drawn as their own
// line), gaps where y < 0 (not fitted in that pass), the last value written
// at its end, and `final` as a square beyond it.
std::string HistoryChart(const std::vector<double>& y, const std::vector<int>& round_start,
                         const std::string& label, double w, double h, const FinalError& final = {}) {
  double high = 0, low = 1e300;
  for (double v : y)
    if (v >= 0) high = std::max(high, v), low = std::min(low, std::max(v, 1e-4));
  if (final.value >= 0) high = std::max(high, final.value), low = std::min(low, std::max(final.value, 1e-4));
  if (high <= 0) return "";
  const int decade_low = int(std::floor(std::log10(low))),
            decade_high = std::max(decade_low + 1, int(std::ceil(std::log10(high))));
  const double left = 40, right = final.value >= 0 ? 136 : 44, up = 14, bottom = h - 30;
  auto X = [&](double i) { return left + (w - left - right) * (y.size() == 1 ? 0.5 : i / (y.size() - 1)); };
  auto Y = [&](double e) {
    const double t = (std::log10(std::max(e, 1e-4)) - decade_low) / (decade_high - decade_low);
    return bottom - (bottom - up) * t;
  };
  auto starts_round = [&](size_t i) {
    return std::find(round_start.begin(), round_start.end(), int(i)) != round_start.end();
  };
  const double dot = y.size() > 40 ? 1.5 : 2.5;
  std::ostringstream s;
  s << "<svg width=" << w << " height=" << h << " role=img aria-label=\"" << EscapeXml(label) << "\">";
  for (int d = decade_low; d <= decade_high; ++d)
    s << "<line x1=" << left << " y1=" << Y(std::pow(10.0, d)) << " x2=" << w - right + 6
      << " y2=" << Y(std::pow(10.0, d)) << " stroke=" << (d == decade_low ? "#888" : "#eee") << " />"
      << "<text x=" << left - 4 << " y=" << Y(std::pow(10.0, d)) + 3 << " font-size=9 text-anchor=end>"
      << std::pow(10.0, d) << "</text>";
  s << "<line x1=" << left << " y1=" << up - 4 << " x2=" << left << " y2=" << bottom << " stroke=#888 />";
  for (size_t r = 0; r < round_start.size(); ++r) {
    const int first = round_start[r];
    if (first < 0 || size_t(first) >= y.size()) continue;
    const double x = first == 0 ? X(0) : (X(first - 1) + X(first)) / 2;
    if (first > 0)
      s << "<line class=round x1=" << x << " y1=" << up - 4 << " x2=" << x << " y2=" << bottom
        << " stroke=#36c stroke-dasharray=4,3 />";
    s << "<text x=" << x + 3 << " y=" << up - 4 << " font-size=9 fill=#36c>round " << r + 1 << "</text>";
  }
  // One polyline per run of fitted passes within a round.
  for (size_t i = 0; i < y.size();) {
    if (y[i] < 0) {
      ++i;
      continue;
    }
    s << "<polyline fill=none stroke=#c33 stroke-width=1.5 points=\"";
    do {
      s << X(i) << "," << Y(y[i]) << " ";
      ++i;
    } while (i < y.size() && y[i] >= 0 && !starts_round(i));
    s << "\"/>";
  }
  size_t last = y.size();
  for (size_t i = 0; i < y.size(); ++i)
    if (y[i] >= 0)
      s << "<circle cx=" << X(i) << " cy=" << Y(y[i]) << " r=" << dot << " fill=#c33 />", last = i;
  if (last < y.size())
    s << "<text x=" << X(last) + 5 << " y=" << Y(y[last]) + 3 << " font-size=9 fill=#c33>"
      << Fixed(y[last], 4) << "</text>";
  if (final.value >= 0) {
    const double x = X(double(y.size() - 1)) + 44, yf = Y(final.value);
    s << "<rect class=final x=" << x - 3.5 << " y=" << yf - 3.5 << " width=7 height=7 fill=#222 />"
      << "<text class=final-value x=" << x + 7 << " y=" << yf + 3 << " font-size=9>final "
      << Fixed(final.value, 4) << "</text><text x=" << x + 7 << " y=" << yf + 13 << " font-size=8 fill=#555>"
      << EscapeXml(final.label) << "</text>";
  }
  // Pass numbers: the first, each round's first and the last.
  std::vector<size_t> ticks = {0, y.size() - 1};
  for (int first : round_start)
    if (first > 0 && size_t(first) < y.size()) ticks.push_back(size_t(first));
  for (size_t i : ticks)
    s << "<text x=" << X(i) << " y=" << bottom + 12 << " font-size=9 text-anchor=middle>" << i + 1
      << "</text>";
  s << "<text x=" << (left + w - right) / 2 << " y=" << h - 4 << " font-size=11 text-anchor=middle>"
    << EscapeXml(label) << "</text></svg>";
  return s.str();
}

// One object's climb of the ladder: each rung tried as a bar of its error
// (log scale, 0.001 to 10), the threshold as a dashed line, the rung kept
// filled: why it stopped where it did.
std::string LadderChart(const std::string& name, const nlohmann::json& m) {
  const auto& rungs = m["rungs"];
  const double w = 60 + 70.0 * rungs.size(), h = 170, pad = 30, bottom = h - 44;
  auto y = [&](double e) {
    const double t = (std::log10(std::clamp(e, 1e-3, 10.0)) + 3) / 4;  // 0.001 -> 0, 10 -> 1
    return bottom - (bottom - 12) * t;
  };
  std::ostringstream s;
  s << "<svg width=" << w << " height=" << h << " role=img aria-label=\"ladder of " << EscapeXml(name)
    << "\">";
  s << "<text x=" << pad << " y=10 font-size=11>" << EscapeXml(name) << ": "
    << EscapeXml(m["model"].get<std::string>()) << "</text>";
  for (double e : {0.001, 0.01, 0.1, 1.0, 10.0})
    s << "<text x=" << pad - 3 << " y=" << y(e) + 3 << " font-size=9 text-anchor=end>" << e << "</text>"
      << "<line x1=" << pad << " y1=" << y(e) << " x2=" << w - 4 << " y2=" << y(e) << " stroke=#eee />";
  for (size_t r = 0; r < rungs.size(); ++r) {
    // A fit that did not finish has no error (null in materials.json): drawn at the top, as "-".
    const bool scored = rungs[r]["error"].is_number();
    const double e = scored ? rungs[r]["error"].get<double>() : 10.0, x = pad + 10 + 70.0 * r;
    const bool kept =
        rungs[r]["model"] == m["model"] && rungs[r].value("variant", "") == m.value("variant", "");
    s << "<rect x=" << x << " y=" << y(e) << " width=44 height=" << bottom - y(e)
      << " fill=" << (kept ? "#36c" : "none") << " stroke=#36c />";
    std::string label = rungs[r]["model"].get<std::string>();
    if (rungs[r].contains("variant")) label = rungs[r]["variant"].get<std::string>() + " mirror";
    if (label == "diffuse_specular") label = "diff.+mirror";
    s << "<text x=" << x + 22 << " y=" << bottom + 12 << " font-size=9 text-anchor=middle>"
      << EscapeXml(label) << "</text>"
      << "<text x=" << x + 22 << " y=" << bottom + 23 << " font-size=9 text-anchor=middle>"
      << (scored ? Fixed(e, 4) : std::string("-")) << "</text>";
    // A glossy rung is judged by its own threshold (docs/ladder.md): drawn over its bar.
    if (rungs[r].contains("threshold") && rungs[r]["threshold"].is_number()) {
      const double t = y(rungs[r]["threshold"].get<double>());
      s << "<line class=rung-threshold x1=" << x - 4 << " y1=" << t << " x2=" << x + 48 << " y2=" << t
        << " stroke=#e80 stroke-width=2 stroke-dasharray=3,2 />"
        << "<text x=" << x + 22 << " y=" << t + 10 << " font-size=9 text-anchor=middle fill=#e80>own "
        << Fixed(rungs[r]["threshold"], 3) << "</text>";
    }
  }
  if (m.contains("threshold"))
    s << "<line x1=" << pad << " y1=" << y(m["threshold"].get<double>()) << " x2=" << w - 4
      << " y2=" << y(m["threshold"].get<double>()) << " stroke=#c33 stroke-dasharray=4,3 />"
      << "<text x=" << w - 4 << " y=" << y(m["threshold"].get<double>()) - 3
      << " font-size=9 text-anchor=end fill=#c33>object's threshold " << Fixed(m["threshold"], 3)
      << "</text>";
  s << "</svg>";
  return s.str();
}

// The anisotropy direction search: the best error at each angle of the
// direction about the normal (METHOD.md: one clear minimum), the angle found marked.
std::string AngleChart(const std::string& name, const nlohmann::json& curve) {
  const double w = 360, h = 160, pad = 40;
  double top = 0, low = 1e300;
  for (const auto& p : curve)
    top = std::max(top, p[1].get<double>()), low = std::min(low, p[1].get<double>());
  top *= 1.05;
  auto X = [&](double deg) { return pad + (w - pad - 12) * (deg + 90) / 180; };
  auto Y = [&](double e) { return (h - pad) - (h - pad - 12) * e / std::max(top, 1e-12); };
  std::ostringstream s;
  s << "<svg width=" << w << " height=" << h << " role=img aria-label=\"anisotropy direction search of "
    << EscapeXml(name) << "\">";
  s << "<line x1=" << pad << " y1=" << h - pad << " x2=" << w - 8 << " y2=" << h - pad << " stroke=#888 />";
  s << "<line x1=" << pad << " y1=8 x2=" << pad << " y2=" << h - pad << " stroke=#888 />";
  s << "<polyline fill=none stroke=#36c stroke-width=2 points=\"";
  for (const auto& p : curve) s << X(p[0].get<double>()) << "," << Y(p[1].get<double>()) << " ";
  s << "\"/>";
  for (const auto& p : curve)
    if (p[1].get<double>() == low)
      s << "<circle cx=" << X(p[0].get<double>()) << " cy=" << Y(low) << " r=4 fill=#c33 />";
  for (int deg : {-90, -45, 0, 45, 90})
    s << "<text x=" << X(deg) << " y=" << h - pad + 14 << " font-size=10 text-anchor=middle>" << deg
      << "</text>";
  s << "<text x=" << pad - 4 << " y=16 font-size=10 text-anchor=end>" << Fixed(top, 3) << "</text>";
  s << "<text x=" << pad - 4 << " y=" << h - pad << " font-size=10 text-anchor=end>0</text>";
  s << "<text x=" << w / 2 << " y=" << h - 4 << " font-size=11 text-anchor=middle>" << EscapeXml(name)
    << ": error vs direction angle (degrees)</text></svg>";
  return s.str();
}

// Two histograms as overlaid step lines in an inline SVG.
std::string HistogramChart(const ReportInput::Histogram& h) {
  const double w = 260, height = 110, pad = 24;
  double peak = 1e-12;
  for (double v : h.photo) peak = std::max(peak, v);
  for (double v : h.synthetic) peak = std::max(peak, v);
  std::ostringstream s;
  s << "<svg width=" << w << " height=" << height << " role=img aria-label=\"histogram "
    << EscapeXml(h.object) << "\">";
  auto line = [&](const std::vector<double>& bins, const char* colour) {
    s << "<polyline fill=none stroke=" << colour << " stroke-width=1.5 points=\"";
    for (size_t i = 0; i < bins.size(); ++i) {
      const double x0 = pad + (w - pad - 6) * double(i) / bins.size(),
                   x1 = pad + (w - pad - 6) * double(i + 1) / bins.size();
      const double y = (height - pad) - (height - pad - 6) * bins[i] / peak;
      s << x0 << "," << y << " " << x1 << "," << y << " ";
    }
    s << "\"/>";
  };
  s << "<line x1=" << pad << " y1=" << height - pad << " x2=" << w - 6 << " y2=" << height - pad
    << " stroke=#888 />";
  line(h.photo, "#333");
  line(h.synthetic, "#c33");
  s << "<text x=" << pad << " y=" << height - 8 << " font-size=10>0</text><text x=" << w - 6
    << " y=" << height - 8 << " font-size=10 text-anchor=end>" << Fixed(h.top, 3) << "</text>";
  s << "<text x=" << w / 2 << " y=12 font-size=11 text-anchor=middle>" << EscapeXml(h.object)
    << "</text></svg>";
  return s.str();
}

}  // namespace

ReportInput::Histogram MakeHistogram(const std::string& object, const Image& photo, const Image& synthetic,
                                     const std::vector<size_t>& pixels, int bins) {
  ReportInput::Histogram h;
  h.object = object;
  auto luminance = [](const Image& im, size_t i) {
    return 0.2126 * im.pixels[3 * i] + 0.7152 * im.pixels[3 * i + 1] + 0.0722 * im.pixels[3 * i + 2];
  };
  std::vector<double> values;
  for (size_t i : pixels)  // (a NaN would break the sort's ordering)
    if (const double v = luminance(photo, i); std::isfinite(v)) values.push_back(v);
  if (values.empty()) return h;
  std::sort(values.begin(), values.end());
  h.top = std::max(values[std::min(values.size() - 1, values.size() * 995 / 1000)] * 1.25, 0.0) + 1e-12;
  h.photo.assign(bins, 0);
  h.synthetic.assign(bins, 0);
  // Negative values (noise about black) in the first bin, the top's outliers in the last.
  auto bin = [&](double v) {
    const double x = std::max(0.0, v) / h.top * bins;
    return x < bins ? int(x) : bins - 1;
  };
  for (size_t i : pixels) {
    h.photo[bin(luminance(photo, i))] += 1.0 / pixels.size();
    h.synthetic[bin(luminance(synthetic, i))] += 1.0 / pixels.size();
  }
  return h;
}

Image IndexPicture(const std::vector<uint16_t>& ids, int width, int height) {
  Image out(width, height, 3);
  for (size_t i = 0; i < ids.size(); ++i) {
    if (!ids[i]) continue;
    // A golden-ratio walk round the hue circle gives neighbours distinct colours.
    const double hue = std::fmod(ids[i] * 0.61803398875, 1.0) * 6;
    const double f = hue - std::floor(hue), v = ids[i] >= 1000 ? 1.0 : 0.85, lo = v * 0.25;
    const double up = lo + (v - lo) * f, down = v - (v - lo) * f;
    double r, g, b;
    switch (int(hue)) {
      case 0:
        r = v, g = up, b = lo;
        break;
      case 1:
        r = down, g = v, b = lo;
        break;
      case 2:
        r = lo, g = v, b = up;
        break;
      case 3:
        r = lo, g = down, b = v;
        break;
      case 4:
        r = up, g = lo, b = v;
        break;
      default:
        r = v, g = lo, b = down;
        break;
    }
    out.pixels[3 * i] = float(r), out.pixels[3 * i + 1] = float(g), out.pixels[3 * i + 2] = float(b);
  }
  return out;
}

Image Diverging(const Image& d, float range) {
  Image out(d.width, d.height, 3);
  for (size_t i = 0; i < size_t(d.width) * d.height; ++i) {
    const float v = (d.pixels[3 * i] + d.pixels[3 * i + 1] + d.pixels[3 * i + 2]) / 3;
    const float t = std::clamp(v / range, -1.0f, 1.0f);
    // white at 0, red (0.8, 0.1, 0.1) at +1, blue (0.1, 0.2, 0.8) at -1
    const float r = t >= 0 ? 1 - 0.2f * t : 1 + 0.9f * t, g = t >= 0 ? 1 - 0.9f * t : 1 + 0.8f * t,
                b = t >= 0 ? 1 - 0.9f * t : 1 + 0.2f * t;
    out.pixels[3 * i] = r, out.pixels[3 * i + 1] = g, out.pixels[3 * i + 2] = b;
  }
  return out;
}

namespace {

// The verdict cell: reliable or not and why; an emitter's Ke source in
// place of a verdict (it is the model's, not measured, unless fitted); the
// parameters at a bound of their fit; and what could not be tested (the
// rungs above the one kept, when they were not tried).
std::string Verdict(const nlohmann::json& m) {
  std::ostringstream h;
  if (m["model"] == "emitter" && m.contains("Ke_source")) {
    h << "<span class=ke-source>Ke from " << EscapeXml(m["Ke_source"].get<std::string>()) << "</span>";
  } else {
    h << (m.value("reliable", true) ? "yes" : "<span class=bad>no</span>");
    if (m.contains("why")) h << ": " << EscapeXml(m["why"].get<std::string>());
  }
  if (m.contains("at_bound")) {
    h << "<div class=at-bound><span class=bad>at a bound of its fit:</span> ";
    for (size_t i = 0; i < m["at_bound"].size(); ++i)
      h << (i ? "; " : "") << EscapeXml(m["at_bound"][i].get<std::string>());
    h << "</div>";
  }
  if (m.contains("higher_rungs"))
    h << "<div class=untested>not tested: " << EscapeXml(m["higher_rungs"].get<std::string>()) << "</div>";
  return h.str();
}

// The materials table: per object its model, parameters with their
// standard errors, error, threshold, pixels, rungs tried and verdict.
std::string MaterialsTable(const nlohmann::json& objects) {
  std::ostringstream h;
  h << "<h2>Materials</h2><table><tr><th>object</th><th>model</th><th>rd (linear RGB)</th><th>rd std. "
       "error</th>"
       "<th>rs (std. error)</th><th>alpha (std. error)</th>"
       "<th>error</th><th>threshold</th><th>usable pixels</th><th>rungs tried</th><th>reliable</th></tr>";
  for (const auto& [name, m] : objects.items()) {
    h << "<tr><td class=l>" << EscapeXml(name) << "</td><td class=l>" << m["model"].get<std::string>()
      << "</td><td class=l>";
    if (m.contains("rd"))
      h << Swatch(m["rd"]) << Fixed(m["rd"][0], 3) << ", " << Fixed(m["rd"][1], 3) << ", "
        << Fixed(m["rd"][2], 3);
    if (m.contains("Ke"))
      h << "Ke " << Fixed(m["Ke"][0], 2) << ", " << Fixed(m["Ke"][1], 2) << ", " << Fixed(m["Ke"][2], 2);
    h << "</td><td>";
    if (m.contains("rd_stderr"))
      h << Fixed(m["rd_stderr"][0], 4) << ", " << Fixed(m["rd_stderr"][1], 4) << ", "
        << Fixed(m["rd_stderr"][2], 4);
    h << "</td><td>";
    if (m.contains("rs")) {
      h << Fixed(m["rs"][0], 3) << ", " << Fixed(m["rs"][1], 3) << ", " << Fixed(m["rs"][2], 3);
      if (m.contains("rs_stderr")) h << " (" << Fixed(m["rs_stderr"][0], 4) << ")";
    }
    h << "</td><td>";
    if (m.contains("alpha"))
      h << Fixed(m["alpha"], 4) << " (" << Fixed(m.value("alpha_stderr", 0.0), 4) << ")";
    if (m.contains("alpha_x"))
      h << "x " << Fixed(m["alpha_x"], 4) << " (" << Fixed(m.value("alpha_x_stderr", 0.0), 4) << "), y "
        << Fixed(m["alpha_y"], 4) << " (" << Fixed(m.value("alpha_y_stderr", 0.0), 4) << ")";
    h << "</td><td>" << (m.contains("error") ? Fixed(m["error"], 4) : "") << "</td><td>"
      << (m.contains("threshold") ? Fixed(m["threshold"], 4) : "") << "</td><td>";
    const bool emitter = m["model"] == "emitter";
    if (emitter)
      h << "&ndash;";  // an emitter is not fitted to its pixels
    else
      h << m.value("pixels", 0);
    if (m.contains("pixels_through_mirror"))
      h << " + " << m["pixels_through_mirror"].get<size_t>() << " in mirrors";
    h << "</td><td class=l>";
    if (m.contains("rungs"))
      for (const auto& r : m["rungs"])
        h << (r.contains("variant") ? r["variant"].get<std::string>() + " mirror"
                                    : r["model"].get<std::string>())
          << " " << (r["error"].is_number() ? Fixed(r["error"], 4) : std::string("-")) << "<br>";
    h << "</td><td class=l>" << Verdict(m) << "</td></tr>";
  }
  h << "</table>";
  return h.str();
}

// The ladder's section: each climbed object's rungs chart, the anisotropy
// direction curves, and why higher rungs were not tried.
std::string LadderSection(const nlohmann::json& objects) {
  std::ostringstream h;
  std::ostringstream charts;
  for (const auto& [name, m] : objects.items())
    if (m.contains("rungs") && m["rungs"].size() > 1) charts << LadderChart(name, m) << " ";
  if (!charts.str().empty())
    h << "<h2>The ladder</h2><p>Each object that diffuse did not explain within its threshold (dashed): "
         "the error "
         "of every rung tried (log scale), the rung kept filled. A rung is kept when it is under the "
         "threshold and "
         "its BIC beats every rung below it (docs/ladder.md).</p>"
      << charts.str();
  for (const auto& [name, m] : objects.items())
    if (m.contains("angle_curve")) h << AngleChart(name, m["angle_curve"]) << " ";
  for (const auto& [name, m] : objects.items()) {
    if (m.contains("higher_rungs"))
      h << "<p class=l><b>" << EscapeXml(name) << "</b>: " << EscapeXml(m["higher_rungs"].get<std::string>())
        << "</p>";
    if (m.contains("ladder_note"))
      h << "<p class=l><b>" << EscapeXml(name) << "</b>: " << EscapeXml(m["ladder_note"].get<std::string>())
        << "</p>";
  }
  return h.str();
}

// The tags table: each detected tag, whether it was used, its RMS error.
std::string TagsTable(const nlohmann::json& tags) {
  std::ostringstream h;
  h << "<h2>Tags</h2><table><tr><th>id</th><th>used</th><th>RMS px</th><th>why</th></tr>";
  for (const auto& t : tags)
    h << "<tr><td>" << t["id"] << "</td><td>" << (t["used"].get<bool>() ? "yes" : "no") << "</td><td>"
      << (t.contains("rms_px") ? Fixed(t["rms_px"], 3) : "") << "</td><td class=l>"
      << EscapeXml(t.value("why", "")) << "</td></tr>";
  h << "</table>";
  return h.str();
}

}  // namespace

void WriteReport(const std::filesystem::path& path, const ReportInput& in) {
  std::ostringstream h;
  h << "<!doctype html><html lang=en><head><meta charset=utf-8><title>lumiere: " << EscapeXml(in.bundle)
    << "</title>"
    << "<style>body{font-family:sans-serif;margin:24px;max-width:1400px;color:#222}h1{font-size:22px}"
       "h2{font-size:17px;margin-top:28px}figure{display:inline-block;margin:0 12px 12px "
       "0;vertical-align:top}"
       "figure img{border:1px solid #ccc;max-width:420px}figure "
       "img.map{width:240px;image-rendering:pixelated}figcaption{font-size:12px;color:#555;max-width:420px}"
       "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;padding:3px "
       "7px;text-align:right}"
       "th{background:#f3f3f3}td.l{text-align:left}.swatch{display:inline-block;width:14px;height:14px;"
       "border:1px solid #999;vertical-align:middle;margin-right:4px}.bad{color:#b00}"
       ".bar{height:12px;width:300px;background:linear-gradient(to right,rgb(25,51,204),#fff,rgb(204,25,25));"
       "border:1px solid #999}.objects{display:flex;flex-wrap:wrap;gap:4px 12px}</style></head><body>";
  h << "<h1>lumiere: " << EscapeXml(in.bundle) << "</h1>";
  const auto& reg = in.registration;
  h << "<p>Registration: RMS "
    << (reg["rms_px"].is_null() ? std::string("- (known pose)") : Fixed(reg["rms_px"], 3) + " px") << ", "
    << (reg.value("reliable", true) ? "reliable" : "<span class=bad>unreliable</span>") << ". ";
  double total = 0;
  uint64_t rays = 0;
  for (const ReportStage& s : in.stages) total += s.seconds, rays += s.rays;
  h << "Total time " << Fixed(total, 2) << " s, " << Thousands(rays)
    << " rays traced (run figures below).</p>";

  h << "<h2>Pictures</h2>";
  for (const ReportPicture& p : in.pictures) {
    std::ifstream f(p.png, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(f)), {});
    h << "<figure><img " << (p.texels ? "class=map " : "") << "alt=\"" << EscapeXml(p.title)
      << "\" src=\"data:image/png;base64," << Base64(bytes) << "\"><figcaption><b>" << EscapeXml(p.title)
      << "</b>. " << EscapeXml(p.caption) << "</figcaption></figure>";
  }
  h << "<p>Difference colour bar: <span style=\"display:inline-block;vertical-align:middle\"><span class=bar "
       "style=\"display:block\"></span><span style=\"font-size:11px\">-"
    << Fixed(in.difference_range, 4) << " &nbsp;&nbsp;&nbsp; 0 (photo = synthetic) &nbsp;&nbsp;&nbsp; +"
    << Fixed(in.difference_range, 4) << " (photo brighter), radiance</span></span></p>";

  h << MaterialsTable(in.materials["objects"]);
  if (in.materials["lumiere"].contains("note"))
    h << "<p>" << EscapeXml(in.materials["lumiere"]["note"].get<std::string>()) << "</p>";
  h << LadderSection(in.materials["objects"]);

  if (!in.histograms.empty()) {
    h << "<h2>Photo (black) and synthetic (red) radiance per object</h2><p>Luminance histograms over each "
         "object's "
         "usable pixels.</p>";
    for (const auto& histogram : in.histograms) h << HistogramChart(histogram) << " ";
  }
  h << "<h2>Convergence</h2><p>The error (the spec's, relative L1) in every diffuse pass of every round of "
       "the ladder, in order; a dashed line where a round begins (the later rounds hold the confirmed "
       "specular objects and observe the surfaces seen in mirrors). Log scale. The passes' error is the "
       "diffuse solve's own; the square after them is the final error, of the final synthetic image with "
       "every object's chosen model over the usable pixels: the one figure under Run figures.</p>"
    << HistoryChart(in.error_per_iteration, in.round_start, "error (all observed pixels) per pass", 760, 200,
                    {in.final_error, "every model"});
  if (!in.object_error_per_iteration.empty()) {
    h << "<h3 style=\"font-size:15px\">Error per pass, per object</h3><p>Each fitted object's error on its "
         "own pixels as a diffuse surface in each pass; gaps where it was not fitted (a confirmed specular "
         "object, held in the later rounds); the square: its final error under the model chosen for it (the "
         "materials table's). Log scale.</p><div class=objects>";
    for (const auto& [name, history] : in.object_error_per_iteration) {
      const nlohmann::json& m = in.materials["objects"][name];
      const FinalError final = {m.contains("error") ? m["error"].get<double>() : -1.0,
                                "as " + m["model"].get<std::string>()};
      h << "<div class=object id=\"convergence-" << EscapeXml(name) << "\">"
        << HistoryChart(history, in.round_start, name, 300, 150, final) << "</div>";
    }
    h << "</div>";
  }
  h << "<h2>Run figures</h2><p>" << in.elements << " radiosity elements; " << in.error_per_iteration.size()
    << " diffuse passes in " << in.round_start.size() << (in.round_start.size() == 1 ? " round" : " rounds")
    << "; final error " << Fixed(in.final_error, 4)
    << " (all usable pixels, the final synthetic image with the specular terms); " << Thousands(rays)
    << " rays traced; " << Fixed(total, 2) << " s.</p>";
  h << "<table><caption style=\"text-align:left;font-size:13px\">Time per stage and rays traced</caption>"
       "<tr><th>stage</th><th>seconds</th><th>rays</th></tr>";
  for (const ReportStage& s : in.stages)
    h << "<tr><td class=l>" << EscapeXml(s.name) << "</td><td>" << Fixed(s.seconds, 3)
      << "</td><td class=rays>" << Thousands(s.rays) << "</td></tr>";
  h << "<tr><th class=l>total</th><th>" << Fixed(total, 3) << "</th><th class=rays>" << Thousands(rays)
    << "</th></tr></table>";
  h << TagsTable(reg["tags"]);
  h << "</body></html>\n";
  WriteFileAtomic(path, h.str());
}

}  // namespace lumiere
