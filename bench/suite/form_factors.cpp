#include "bench/suite/common.h"

namespace lumiere {
namespace {

// ---------------------------------------------------------------- item 1
// Howell's closed forms (docs/form_factors.md, core/render/form_factor_test.cpp,
// core/render/hemicube_test.cpp).
struct AnalyticCase {
  std::string name;
  Loop receiver, emitter;  // receiver empty: the point (0, 0, 0) facing +z
  double exact = 0;
  int hemicube_points = 16;  // n: n x n hemicubes on a quad receiver, n^2 per triangle otherwise
  // In the summary's mean and max (the cases whose hemicubes share the
  // closed-form tests' 16 x 16 receiver points).
  bool summarised = true;
};

std::vector<AnalyticCase> AnalyticCases() {
  std::vector<AnalyticCase> cases;
  cases.push_back({"point_under_unit_square",
                   {},
                   {{-0.5, -0.5, 1}, {-0.5, 0.5, 1}, {0.5, 0.5, 1}, {0.5, -0.5, 1}},
                   0.239456});
  cases.push_back({"parallel_unit_squares", Rectangle(1, 1, 0, false), Rectangle(1, 1, 1, true), 0.199825});
  cases.push_back(
      {"plates_1x1.5_0.5_apart", Rectangle(1, 1.5, 0, false), Rectangle(1, 1.5, 0.5, true), 0.475576});
  cases.push_back({"perpendicular_unit_squares",
                   Rectangle(1, 1, 0, false),
                   {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}},
                   0.200044});
  // A 128-gon fanned into 126 triangles: 4^2 hemicubes per triangle (2016)
  // keep the 512-cell buffers affordable; the tests use 16^2.
  // Ray casting at 4^2 points per triangle errs by 0.48% there: that floor
  // is the receiver's sampling, not the hemicube's; the summary leaves it out.
  cases.push_back(
      {"coaxial_discs_r_eq_h", Disc(1, 0, 128, false), Disc(1, 1, 128, true), 0.381966, 4, false});
  return cases;
}

// The emitter as hemicube polygons: itself with at most 8 corners, else
// convex pieces of the first corner and 7 consecutive ones.
struct Pieces {
  std::vector<Loop> loops;
  std::vector<HemicubePolygon> list;
};
Pieces AsPolygons(const Loop& loop) {
  Pieces p;
  if (loop.size() <= 8) {
    p.loops.push_back(loop);
  } else {
    for (size_t k = 1; k + 1 < loop.size(); k += 6) {
      Loop piece = {loop[0]};
      for (size_t m = k; m < std::min(loop.size(), k + 7); ++m) piece.push_back(loop[m]);
      p.loops.push_back(piece);
    }
  }
  for (const Loop& l : p.loops) p.list.push_back({l.data(), int(l.size()), 0});
  return p;
}

// F(receiver -> emitter) by hemicubes over receiver points, weighted as
// PolygonToPolygonFormFactor does (hemicube_test.cpp's HemicubePatch).
double HemicubeForm(const AnalyticCase& c, Hemicube& hemicube) {
  const Pieces target = AsPolygons(c.emitter);
  double f = 0;
  if (c.receiver.empty()) {
    hemicube.Accumulate({0, 0, 0}, {0, 0, 1}, target.list, 1.0, &f);
    return f;
  }
  const Loop& r = c.receiver;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < r.size(); ++i) normal += r[i].cross(r[(i + 1) % r.size()]);
  normal.normalize();
  const int n = c.hemicube_points;
  if (r.size() == 4) {
    const Eigen::Vector3d u = r[1] - r[0], v = r[3] - r[0];
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        hemicube.Accumulate(r[0] + (i + 0.5) / n * u + (j + 0.5) / n * v, normal, target.list, 1.0 / (n * n),
                            &f);
    return f;
  }
  double area = 0;
  for (size_t k = 1; k + 1 < r.size(); ++k) {
    const std::array<Eigen::Vector3d, 3> tri = {r[0], r[k], r[k + 1]};
    const double a = 0.5 * (tri[1] - tri[0]).cross(tri[2] - tri[0]).norm();
    const auto points = TrianglePoints(tri, n);
    for (const auto& p : points) hemicube.Accumulate(p, normal, target.list, a / points.size(), &f);
    area += a;
  }
  return f / area;
}

double RayCastForm(const AnalyticCase& c, int samples) {
  if (c.receiver.empty()) return PointToPolygonFormFactor({0, 0, 0}, {0, 0, 1}, c.emitter);
  return PolygonToPolygonFormFactor(c.receiver, c.emitter, samples);
}

// A method and its setting.
struct Setting {
  std::string method;  // raycast, zbuffer, abuffer
  int value;           // receiver samples n (n x n) or hemicube cells R
};

std::vector<Setting> Settings(bool quick) {
  std::vector<Setting> settings;
  for (int n : quick ? std::vector<int>{1, 2, 4, 8, 16} : std::vector<int>{1, 2, 4, 8, 16, 32})
    settings.push_back({"raycast", n});
  const std::vector<int> cells =
      quick ? std::vector<int>{16, 32, 64, 128} : std::vector<int>{16, 32, 64, 128, 256, 512};
  for (int r : cells) settings.push_back({"zbuffer", r});
  for (int r : cells) settings.push_back({"abuffer", r});
  return settings;
}

// The two tables' notes and columns.
void DescribeTables(Table* per_case, Table* summary) {
  per_case->notes = {
      "form factor F(receiver -> emitter) per case against Howell's closed form (docs/form_factors.md)",
      "raycast: the closed form averaged over n x n receiver points (n^2 per triangle of a disc); "
      "no occluder, so no visibility ray is cast",
      "zbuffer / abuffer: hemicube of R x R top cells at 16 x 16 receiver points (discs: 4^2 per "
      "triangle, 2016)",
      "seconds: one evaluation of the case"};
  per_case->columns = {"method", "setting",        "samples_or_cells", "case",       "value",
                       "exact",  "relative_error", "seconds",          "cpu_seconds"};
  summary->notes = {
      "per method and setting over the four polygon cases of form_factors.csv (the hemicubes at 16 x 16 "
      "receiver points): mean and max relative error, total time of one evaluation of each",
      "the coaxial discs apart (the hemicubes at 4^2 points per triangle, whose sampling alone errs by "
      "0.48%: ray casting at 4x4)",
      "time_ratio: seconds over ray casting's at 16 x 16 receiver points (the closed-form tests' "
      "setting) in this run"};
  summary->columns = {"method",
                      "setting",
                      "samples_or_cells",
                      "mean_relative_error",
                      "max_relative_error",
                      "seconds",
                      "time_ratio_vs_raycast_16",
                      "cpu_seconds",
                      "discs_relative_error",
                      "discs_seconds"};
}

}  // namespace

Section FormFactors(const BenchSettings& s, const Machine& machine, Steps& steps) {
  const std::vector<AnalyticCase> cases = AnalyticCases();
  const std::vector<Setting> settings = Settings(s.quick);

  Table per_case, summary;
  DescribeTables(&per_case, &summary);
  struct Row {
    double mean = 0, max = 0, seconds = 0, cpu_seconds = 0, disc_error = 0, disc_seconds = 0;
  };
  const double summarised =
      double(std::count_if(cases.begin(), cases.end(), [](auto& c) { return c.summarised; }));
  std::vector<Row> results;
  nlohmann::json json_rows = nlohmann::json::array();
  for (size_t k = 0; k < settings.size(); ++k) {
    steps.Step("form factors", k, settings.size());
    const Setting& setting = settings[k];
    std::unique_ptr<Hemicube> hemicube;
    if (setting.method != "raycast")
      hemicube = std::make_unique<Hemicube>(
          setting.value, setting.method == "zbuffer" ? HemicubeBuffer::kZBuffer : HemicubeBuffer::kABuffer);
    Row row;
    nlohmann::json errors = nlohmann::json::object();
    for (const AnalyticCase& c : cases) {
      double value = 0;
      auto evaluate = [&] { value = hemicube ? HemicubeForm(c, *hemicube) : RayCastForm(c, setting.value); };
      const Timing seconds = TimeIt(evaluate, s.min_seconds / cases.size());
      const double error = std::abs(value - c.exact) / c.exact;
      if (c.summarised) {
        row.mean += error / summarised;
        row.max = std::max(row.max, error);
        row.seconds += seconds;
        row.cpu_seconds += seconds.cpu;
      } else {
        row.disc_error = error;
        row.disc_seconds = seconds;
      }
      errors[c.name] = error;
      const std::string label = setting.method == "raycast" ? std::to_string(setting.value) + "x" +
                                                                  std::to_string(setting.value) + " points"
                                                            : std::to_string(setting.value) + " cells";
      per_case.rows.push_back({setting.method, label, std::to_string(setting.value), c.name,
                               Fmt(value, "%.9f"), Fmt(c.exact, "%.6f"), Fmt(error, "%.3e"),
                               Fmt(seconds, "%.4e"), Fmt(seconds.cpu, "%.4e")});
    }
    results.push_back(row);
    json_rows.push_back({{"method", setting.method},
                         {"samples_or_cells", setting.value},
                         {"mean_relative_error", row.mean},
                         {"max_relative_error", row.max},
                         {"seconds", row.seconds},
                         {"cpu_seconds", row.cpu_seconds},
                         {"discs_relative_error", row.disc_error},
                         {"discs_seconds", row.disc_seconds},
                         {"relative_error", errors}});
  }
  // The baseline: ray casting at 16 x 16 (present in both modes).
  double baseline = 0;
  for (size_t k = 0; k < settings.size(); ++k)
    if (settings[k].method == "raycast" && settings[k].value == 16) baseline = results[k].seconds;
  for (size_t k = 0; k < settings.size(); ++k) {
    const double ratio = results[k].seconds / baseline;
    json_rows[k]["time_ratio_vs_raycast_16"] = ratio;
    summary.rows.push_back(
        {settings[k].method,
         settings[k].method == "raycast"
             ? std::to_string(settings[k].value) + "x" + std::to_string(settings[k].value) + " points"
             : std::to_string(settings[k].value) + " cells",
         std::to_string(settings[k].value), Fmt(results[k].mean, "%.3e"), Fmt(results[k].max, "%.3e"),
         Fmt(results[k].seconds, "%.4e"), Fmt(ratio, "%.3f"), Fmt(results[k].cpu_seconds, "%.4e"),
         Fmt(results[k].disc_error, "%.3e"), Fmt(results[k].disc_seconds, "%.4e")});
  }

  size_t k_first_cells = 0;  // the first hemicube setting
  while (settings[k_first_cells].method == "raycast") ++k_first_cells;
  Chart chart;
  chart.title = "Form factors: error vs time on Howell's closed forms";
  chart.x_label = "seconds (one evaluation of each of the 4 polygon cases)";
  chart.y_label = "mean relative error (4 polygon cases)";
  chart.notes = {
      "ray cast: 1x1 to " + std::to_string(s.quick ? 16 : 32) + "x" + std::to_string(s.quick ? 16 : 32) +
          " receiver points; hemicubes (16 x 16 points): " + std::to_string(settings[k_first_cells].value) +
          " to " + std::to_string(settings.back().value) + " cells",
      machine.Line()};
  for (const char* method : {"raycast", "zbuffer", "abuffer"}) {
    ChartSeries series;
    series.name = std::string(method) == "raycast"   ? "ray cast (receiver points)"
                  : std::string(method) == "zbuffer" ? "Z-buffer hemicube (cells)"
                                                     : "A-buffer hemicube (cells)";
    for (size_t k = 0; k < settings.size(); ++k)
      if (settings[k].method == method) {
        series.x.push_back(results[k].seconds);
        series.y.push_back(std::max(results[k].mean, 1e-9));
      }
    chart.series.push_back(series);
  }

  Section out;
  out.files = {{"form_factors.csv", per_case.Text(machine, s.quick)},
               {"form_factors_summary.csv", summary.Text(machine, s.quick)},
               {"form_factors.svg", LogLogSvg(chart)}};
  out.summary = json_rows;
  for (size_t k = 0; k < settings.size(); ++k)
    if ((settings[k].method == "raycast" && (settings[k].value == 4 || settings[k].value == 16)) ||
        (settings[k].method != "raycast" && settings[k].value == 64))
      out.lines.push_back(
          "form factors  " + settings[k].method + " " + std::to_string(settings[k].value) +
          (settings[k].method == "raycast" ? "x" + std::to_string(settings[k].value) : " cells") +
          ": mean error " + Fmt(100 * results[k].mean, "%.3f") + "%, max " +
          Fmt(100 * results[k].max, "%.3f") + "%, " + Fmt(1e3 * results[k].seconds, "%.3g") + " ms (x" +
          Fmt(results[k].seconds / baseline, "%.3g") + " raycast 16x16); discs " +
          Fmt(100 * results[k].disc_error, "%.3f") + "%");
  return out;
}

}  // namespace lumiere
