// `lumiere bench [--quick] --out DIR`: speed against accuracy, measured on
// this machine, as CSV tables and log-log SVG charts (docs/benchmarks.md):
//   form_factors*.csv/.svg  form-factor error vs time per method on Howell's
//                           closed forms (issue 9, item 1);
//   radiosity.csv/.svg      progressive refinement's error vs time against a
//                           converged Gauss-Seidel solve, Cornell box (item 2);
//   hierarchical.csv        hierarchical radiosity's error vs time over its
//                           epsilon, the same reference (item 2; on radiosity.svg);
//   scaling_*.csv/.svg      time vs pixels and vs elements with the fitted
//                           log-log slope (item 5);
//   detection.csv/.svg      tag detection time vs resolution and decimation
//                           (item 6);
//   forward_vs_cycles.csv/.svg  the forward render's error vs time per
//                           form-factor method and solver setting, beside
//                           Blender Cycles at several sample counts on the
//                           same view, timed in the same run (item 3);
//   recovery_budget.csv/.svg  recovery's accuracy per rung vs the time of
//                           `recover --budget` (item 4).
// Everything is measured before anything is written; each file is then
// written to a temporary name and renamed, so Ctrl-C leaves no partial file.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "app/build_info.h"
#include "app/chart.h"
#include "app/commands.h"
#include "app/output.h"
#include "bench/forward_error.h"
#include "calib/grey_image.h"
#include "calib/tag_detector.h"
#include "core/bundle.h"
#include "core/form_factor.h"
#include "core/form_factor_rows.h"
#include "core/forward.h"
#include "core/hemicube.h"
#include "core/hierarchical.h"
#include "core/image_io.h"
#include "core/json_field.h"
#include "core/mesh.h"
#include "core/radiosity.h"
#include "core/raycaster.h"
#include "core/seconds.h"
#include "core/synthetic.h"
#include "core/test_loops.h"
#include "core/text_file.h"

#ifndef LUMIERE_SOURCE_DIR
#define LUMIERE_SOURCE_DIR "."
#endif

namespace lumiere {
namespace {

using Clock = SteadyClock;

std::string Fmt(double v, const char* format = "%.6g") {
  char text[48];
  std::snprintf(text, sizeof text, format, v);
  return text;
}

// The machine and the run, noted at the top of every CSV.
struct Machine {
  unsigned cores = 0;
  std::string cpu = "unknown";
  std::string date;  // UTC, ISO 8601
  std::string load;  // the 1-minute load average (other work on the machine)

  static Machine This() {
    Machine m;
    m.cores = std::thread::hardware_concurrency();
    std::ifstream info("/proc/cpuinfo");
    for (std::string line; std::getline(info, line);)
      if (line.rfind("model name", 0) == 0) {
        const size_t colon = line.find(':');
        if (colon != std::string::npos) m.cpu = line.substr(line.find_first_not_of(" \t", colon + 1));
        break;
      }
    std::ifstream("/proc/loadavg") >> m.load;
    const std::time_t now = std::time(nullptr);
    char text[32];
    std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    m.date = text;
    return m;
  }
  std::string Line() const { return std::to_string(cores) + " cores, " + cpu + ", " + date; }
};

// A CSV table: '#' comment lines (the machine first), a header, rows.
struct Table {
  std::vector<std::string> notes;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;

  std::string Text(const Machine& machine, bool quick) const {
    std::string text =
        "# lumiere bench" + std::string(quick ? " --quick" : "") + ", lumiere " + Version() + "\n";
    text += "# machine: " + machine.Line() + ", load average " + machine.load +
            " at the start; seconds: wall time, cpu_seconds: this process's CPU time (all threads)\n";
    for (const std::string& n : notes) text += "# " + n + "\n";
    auto line = [&](const std::vector<std::string>& cells) {
      for (size_t i = 0; i < cells.size(); ++i) text += (i ? "," : "") + cells[i];
      text += "\n";
    };
    line(columns);
    for (const auto& r : rows) line(r);
    return text;
  }
};

// Ctrl-C between measurements: the progress line asks; a stop throws, and
// main reports "interrupted" with exit code 130 (nothing has been written).
class Steps {
 public:
  Steps(bool quiet, std::function<bool()> interrupted) : line_(quiet, std::move(interrupted)) {}
  void Step(const std::string& stage, size_t done, size_t total) {
    if (!line_.Count(stage, done, total)) throw std::runtime_error("cancelled");
  }
  // For long calls (form factors, pixel geometry): a percentage line, and a
  // cancel ("cancelled" thrown by the callee) on Ctrl-C.
  Progress Stage(const std::string& stage) { return line_.Stage(stage); }
  void Done() { line_.Done(); }

 private:
  ProgressLine line_;
};

// This process's CPU time, all threads, seconds.
double CpuSeconds() {
  timespec t{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * t.tv_nsec;
}

// Wall time (what the charts show) and CPU time of one run. On a machine
// shared with other work the wall time of single-threaded code is inflated
// and its CPU time is not.
struct Timing {
  double wall = 0, cpu = 0;
  operator double() const { return wall; }
};

// Mean times of fn() over repetitions until `min_seconds` of wall time have
// passed, one run at least, after one untimed warm-up (a first run pays for
// its fresh pages: 4x on 1280x960 tag detection here). Runs of a second or
// more are timed once, warm-up included.
template <class F>
Timing TimeIt(F&& fn, double min_seconds) {
  auto start = Clock::now();
  double cpu = CpuSeconds();
  fn();
  const Timing first{SecondsSince(start), CpuSeconds() - cpu};
  if (first.wall >= std::max(min_seconds, 1.0)) return first;
  int runs = 0;
  start = Clock::now();
  cpu = CpuSeconds();
  do {
    fn();
    ++runs;
  } while (SecondsSince(start) < min_seconds);
  return {SecondsSince(start) / runs, (CpuSeconds() - cpu) / runs};
}

// ---------------------------------------------------------------- item 1
// Howell's closed forms (docs/form_factors.md, core/form_factor_test.cpp,
// core/hemicube_test.cpp).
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

struct Section {
  std::vector<std::pair<std::string, std::string>> files;  // name, contents
  nlohmann::json summary;
  std::vector<std::string> lines;  // for people
};

struct BenchSettings {
  bool quick = false;
  std::filesystem::path fixtures;
  double min_seconds = 0.1;  // per timed measurement
};

Section FormFactors(const BenchSettings& s, const Machine& machine, Steps& steps) {
  const std::vector<AnalyticCase> cases = AnalyticCases();
  struct Setting {
    std::string method;  // raycast, zbuffer, abuffer
    int value;           // receiver samples n (n x n) or hemicube cells R
  };
  std::vector<Setting> settings;
  for (int n : s.quick ? std::vector<int>{1, 2, 4, 8, 16} : std::vector<int>{1, 2, 4, 8, 16, 32})
    settings.push_back({"raycast", n});
  const std::vector<int> cells =
      s.quick ? std::vector<int>{16, 32, 64, 128} : std::vector<int>{16, 32, 64, 128, 256, 512};
  for (int r : cells) settings.push_back({"zbuffer", r});
  for (int r : cells) settings.push_back({"abuffer", r});

  Table per_case, summary;
  per_case.notes = {
      "form factor F(receiver -> emitter) per case against Howell's closed form (docs/form_factors.md)",
      "raycast: the closed form averaged over n x n receiver points (n^2 per triangle of a disc); "
      "no occluder, so no visibility ray is cast",
      "zbuffer / abuffer: hemicube of R x R top cells at 16 x 16 receiver points (discs: 4^2 per "
      "triangle, 2016)",
      "seconds: one evaluation of the case"};
  per_case.columns = {"method", "setting",        "samples_or_cells", "case",       "value",
                      "exact",  "relative_error", "seconds",          "cpu_seconds"};
  summary.notes = {
      "per method and setting over the four polygon cases of form_factors.csv (the hemicubes at 16 x 16 "
      "receiver points): mean and max relative error, total time of one evaluation of each",
      "the coaxial discs apart (the hemicubes at 4^2 points per triangle, whose sampling alone errs by "
      "0.48%: ray casting at 4x4)",
      "time_ratio: seconds over ray casting's at 16 x 16 receiver points (the closed-form tests' "
      "setting) in this run"};
  summary.columns = {"method",
                     "setting",
                     "samples_or_cells",
                     "mean_relative_error",
                     "max_relative_error",
                     "seconds",
                     "time_ratio_vs_raycast_16",
                     "cpu_seconds",
                     "discs_relative_error",
                     "discs_seconds"};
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

  Chart chart;
  chart.title = "Form factors: error vs time on Howell's closed forms";
  chart.x_label = "seconds (one evaluation of each of the 4 polygon cases)";
  chart.y_label = "mean relative error (4 polygon cases)";
  chart.notes = {"ray cast: 1x1 to " + std::to_string(s.quick ? 16 : 32) + "x" +
                     std::to_string(s.quick ? 16 : 32) + " receiver points; hemicubes (16 x 16 points): " +
                     std::to_string(cells.front()) + " to " + std::to_string(cells.back()) + " cells",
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

// ---------------------------------------------------------------- items 2, 5
// The Cornell fixture: scene, known pose, true reflectances.
struct Cornell {
  Bundle bundle;
  std::vector<Eigen::Vector3d> rho;
  double extent = 0;
  double exposure_scale = 1;  // the frames' stored value per unit radiance (truth.json render.exposure_scale)

  explicit Cornell(const std::filesystem::path& fixtures) {
    const std::filesystem::path root = fixtures / "cornell";
    bundle = LoadBundle(root / "bundle");
    if (!bundle.KnownPose() || !bundle.camera)
      throw InputError((root / "bundle/camera.json").string(), "field 'cam_from_world'",
                       "the bench needs the Cornell box's known pose");
    const std::string truth_path = (root / "truth.json").string();
    const nlohmann::json truth = ReadJsonFile(truth_path, truth_path);
    rho.assign(bundle.scene.objects.size(), Eigen::Vector3d::Zero());
    for (size_t o = 0; o < rho.size(); ++o) {
      const auto& m = truth.at("materials").at(bundle.scene.objects[o].name);
      if (m.contains("rd"))
        rho[o] = {m["rd"][0].get<double>(), m["rd"][1].get<double>(), m["rd"][2].get<double>()};
    }
    extent = bundle.scene.Bounds().sizes().maxCoeff();
    exposure_scale = truth.at("render").at("exposure_scale").get<double>();
  }
};

// Area-weighted relative RMS difference of B (all channels) from `reference`.
double RelativeRms(const Mesh& mesh, const std::vector<Eigen::Vector3d>& B,
                   const std::vector<Eigen::Vector3d>& reference) {
  double d = 0, r = 0;
  for (size_t i = 0; i < B.size(); ++i) {
    d += mesh.elements[i].area * (B[i] - reference[i]).squaredNorm();
    r += mesh.elements[i].area * reference[i].squaredNorm();
  }
  return std::sqrt(d / r);
}

// Item 1 on a real scene: one row of the Cornell box's form-factor matrix
// per method (rays and occluders included), at recover's element size. No
// closed form there: each row is compared with ray casting's at its default
// setting (the L1 difference over the row, and the row sums).
Section FormFactorRowsOnCornell(const BenchSettings& s, const Machine& machine, const Cornell& cornell,
                                Steps& steps) {
  const Scene& scene = cornell.bundle.scene;
  RadiosityOptions base;
  base.mesh.element_size = cornell.extent / 16;
  const Mesh mesh = BuildMesh(scene, base.mesh);
  const RayCaster occluders(scene);
  const int n = int(mesh.elements.size());
  std::vector<int> receivers;  // 8 rows spread over the mesh (every object's share alike)
  for (int k = 0; k < 8; ++k) receivers.push_back(int((k + 0.5) * n / 8));
  struct Setting {
    std::string method;
    int value;  // visibility samples v (v^2 rays per pair) or hemicube cells
  };
  std::vector<Setting> settings = {{"raycast", 2},  {"raycast", 1},  {"raycast", 4},
                                   {"zbuffer", 32}, {"zbuffer", 64}, {"zbuffer", 128},
                                   {"abuffer", 32}, {"abuffer", 64}, {"abuffer", 128}};
  Table table;
  table.notes = {
      "Cornell box, " + std::to_string(n) + " elements of " + Fmt(1e3 * base.mesh.element_size, "%.1f") +
          " mm; rows of 8 receivers spread over the mesh, one thread (FormFactorRows::Row)",
      "raycast: closed form x the visibility of v^2 Embree rays per pair (default v = 2; near pairs "
      "and emitters at 4^2 receiver points); zbuffer / abuffer: one hemicube of R cells per receiver "
      "(near pairs and emitters: closed form x the hemicube's visibility)",
      "seconds: per row; time_ratio: over ray casting's at v = 2 in this run; l1_vs_raycast: sum over "
      "the 8 rows of |F - F_raycast(v = 2)| / sum of F_raycast; row_sum: mean over the 8 rows of sum_j F_ij"};
  table.columns = {"method",        "samples_or_cells", "seconds", "cpu_seconds", "time_ratio_vs_raycast_2",
                   "l1_vs_raycast", "row_sum"};
  std::vector<std::vector<float>> reference;
  double baseline = 0;
  nlohmann::json rows = nlohmann::json::array();
  std::vector<std::string> lines;
  for (size_t k = 0; k < settings.size(); ++k) {
    steps.Step("form factor rows", k, settings.size());
    RadiosityOptions options = base;
    if (settings[k].method == "raycast") {
      options.visibility_samples = settings[k].value;
    } else {
      options.method =
          settings[k].method == "zbuffer" ? FormFactorMethod::kHemicube : FormFactorMethod::kABuffer;
      options.hemicube_cells = settings[k].value;
    }
    const auto method = MakeFormFactorRows(scene, mesh, options, &occluders);
    std::vector<std::vector<float>> values(receivers.size(), std::vector<float>(n));
    const Timing seconds = TimeIt(
        [&] {
          for (size_t r = 0; r < receivers.size(); ++r) method->Row(receivers[r], values[r].data());
        },
        s.min_seconds);
    const double per_row = seconds.wall / receivers.size(), cpu_per_row = seconds.cpu / receivers.size();
    if (k == 0) reference = values, baseline = per_row;
    double l1 = 0, total = 0, row_sum = 0;
    for (size_t r = 0; r < receivers.size(); ++r)
      for (int j = 0; j < n; ++j) {
        l1 += std::abs(double(values[r][j]) - reference[r][j]);
        total += reference[r][j];
        row_sum += values[r][j] / double(receivers.size());
      }
    table.rows.push_back({settings[k].method, std::to_string(settings[k].value), Fmt(per_row, "%.4e"),
                          Fmt(cpu_per_row, "%.4e"), Fmt(per_row / baseline, "%.3f"), Fmt(l1 / total, "%.3e"),
                          Fmt(row_sum, "%.5f")});
    rows.push_back({{"method", settings[k].method},
                    {"samples_or_cells", settings[k].value},
                    {"seconds_per_row", per_row},
                    {"cpu_seconds_per_row", cpu_per_row},
                    {"time_ratio_vs_raycast_2", per_row / baseline},
                    {"l1_vs_raycast", l1 / total},
                    {"row_sum", row_sum}});
    if (settings[k].value == 2 || settings[k].value == 64)
      lines.push_back(settings[k].method + " " + Fmt(1e3 * per_row, "%.3g") + " ms (x" +
                      Fmt(per_row / baseline, "%.2f") + ", L1 " + Fmt(100 * l1 / total, "%.2f") + "%)");
  }
  Section out;
  out.files = {{"form_factor_rows.csv", table.Text(machine, s.quick)}};
  out.summary = rows;
  std::string line = "form factors  Cornell row (" + std::to_string(n) + " elements): ";
  for (size_t i = 0; i < lines.size(); ++i) line += (i ? ", " : "") + lines[i];
  out.lines.push_back(line);
  return out;
}

// Item 2's hierarchical epsilon: hierarchical radiosity (core/hierarchical.h)
// on the same scene against the same Gauss-Seidel reference as progressive
// refinement, its B at each reference element the mean of the leaves at the
// element's 2 x 2 points. The hierarchy computes its own form factors, so
// its time is the whole solve (one thread). Also the error of its final
// gather's indirect irradiance (what `render --method hierarchical` uses)
// against the reference's, sum_j F_ij (B_j - E_j).
Section Hierarchical(const BenchSettings& s, const Machine& machine, const Cornell& cornell,
                     const RadiositySystem& system, const RadiositySolution& reference,
                     const RayCaster& occluders, double solve_seconds, Steps& steps) {
  const Scene& scene = cornell.bundle.scene;
  const std::vector<double> epsilons =
      s.quick ? std::vector<double>{2, 1, 0.5, 0.25} : std::vector<double>{2, 1, 0.5, 0.25, 0.125};
  const HierarchicalOptions defaults;
  const std::vector<Eigen::Vector3d> reference_indirect =
      IndirectIrradiance(system, reference, system.Emission(scene, nullptr));
  const Mesh& mesh = system.mesh();
  Table table;
  table.notes = {
      "Cornell box (true reflectances); hierarchical radiosity (HierarchicalRadiosity, one thread) over its "
      "16 "
      "polygons, min_area (extent / 64)^2, min_contribution " +
          Fmt(defaults.min_contribution, "%g") + ", v = " + std::to_string(defaults.visibility_samples) +
          " (v^2 rays per link); reference: radiosity.csv's "
          "Gauss-Seidel solve on " +
          std::to_string(system.size()) + " elements",
      "seconds: the whole solve (refinement with its form factors and rays, gathers, push-pull); "
      "time_ratio_vs_solve: over the reference's Gauss-Seidel solve alone (its form factors not counted)",
      "relative_rms_error: as radiosity.csv (area-weighted over the reference's elements, B the leaves' mean "
      "at "
      "each element's 2 x 2 points); surfaces_relative_rms_error: the same without the light's elements",
      "indirect_relative_l1: the final gather's indirect irradiance (GatherIndirect, what render --method "
      "hierarchical uses) against the reference's sum_j F_ij (B_j - E_j), area-weighted L1; gather_seconds: "
      "its time"};
  table.columns = {"epsilon",
                   "links",
                   "leaves",
                   "iterations",
                   "seconds",
                   "cpu_seconds",
                   "relative_rms_error",
                   "surfaces_relative_rms_error",
                   "indirect_relative_l1",
                   "gather_seconds",
                   "time_ratio_vs_solve"};
  nlohmann::json rows = nlohmann::json::array();
  std::vector<std::string> cells;
  for (size_t k = 0; k < epsilons.size(); ++k) {
    steps.Step("hierarchical radiosity", k, epsilons.size());
    HierarchicalOptions options;
    options.epsilon = epsilons[k];
    std::unique_ptr<HierarchicalRadiosity> h;
    const Timing seconds = TimeIt(
        [&] {
          h = std::make_unique<HierarchicalRadiosity>(scene, cornell.rho, options, &occluders, nullptr,
                                                      steps.Stage("hierarchical radiosity"));
        },
        s.min_seconds);
    const auto B = h->SampleMesh(mesh, HierarchicalRadiosity::Quantity::kRadiosity);
    std::vector<Eigen::Vector3d> B_surfaces = B, reference_surfaces = reference.B;
    for (int i = 0; i < system.size(); ++i) {
      const Element& e = mesh.elements[i];
      if (scene.PolygonEmits(scene.objects[e.object].polygons[e.polygon]))
        B_surfaces[i].setZero(), reference_surfaces[i].setZero();
    }
    std::vector<Eigen::Vector3d> indirect;
    const Timing gather = TimeIt([&] { indirect = h->GatherIndirect(mesh, &occluders); }, s.min_seconds);
    double d = 0, r = 0;
    for (int i = 0; i < system.size(); ++i) {
      d += mesh.elements[i].area * (indirect[i] - reference_indirect[i]).cwiseAbs().sum();
      r += mesh.elements[i].area * reference_indirect[i].cwiseAbs().sum();
    }
    const HierarchicalStats& stats = h->stats();
    const double error = RelativeRms(mesh, B, reference.B),
                 surfaces = RelativeRms(mesh, B_surfaces, reference_surfaces);
    table.rows.push_back({Fmt(epsilons[k], "%g"), std::to_string(stats.links), std::to_string(stats.leaves),
                          std::to_string(stats.iterations), Fmt(seconds, "%.4e"), Fmt(seconds.cpu, "%.4e"),
                          Fmt(error, "%.3e"), Fmt(surfaces, "%.3e"), Fmt(d / r, "%.3e"), Fmt(gather, "%.4e"),
                          Fmt(seconds / solve_seconds, "%.3f")});
    rows.push_back({{"epsilon", epsilons[k]},
                    {"links", stats.links},
                    {"leaves", stats.leaves},
                    {"iterations", stats.iterations},
                    {"seconds", seconds.wall},
                    {"cpu_seconds", seconds.cpu},
                    {"relative_rms_error", error},
                    {"surfaces_relative_rms_error", surfaces},
                    {"indirect_relative_l1", d / r},
                    {"gather_seconds", gather.wall}});
    cells.push_back("eps " + Fmt(epsilons[k], "%g") + ": " + Fmt(100 * surfaces, "%.3g") + "% (indirect " +
                    Fmt(100 * d / r, "%.3g") + "%) in " + Fmt(1e3 * seconds, "%.3g") + " ms, " +
                    std::to_string(stats.links) + " links");
  }
  Section out;
  out.files = {{"hierarchical.csv", table.Text(machine, s.quick)}};
  out.summary = rows;
  for (size_t i = 0; i < cells.size(); i += 2) {
    std::string line = i ? "              " : "              hierarchical (error without the light) ";
    line += cells[i] + (i + 1 < cells.size() ? "; " + cells[i + 1] : "");
    out.lines.push_back(line);
  }
  return out;
}

// The hierarchy's rows as a series of radiosity.svg (error vs seconds).
ChartSeries HierarchicalSeries(const Section& hierarchical) {
  ChartSeries series;
  series.name = "hierarchical radiosity (epsilon)";
  for (const auto& row : hierarchical.summary) {
    series.x.push_back(row["seconds"].get<double>());
    series.y.push_back(row["relative_rms_error"].get<double>());
  }
  return series;
}

Section Radiosity(const BenchSettings& s, const Machine& machine, const Cornell& cornell, Steps& steps) {
  RadiosityOptions options;
  const int divisions = s.quick ? 8 : 16;  // 16: recover's default element size (extent / 16)
  options.mesh.element_size = cornell.extent / divisions;
  const RayCaster occluders(cornell.bundle.scene);
  steps.Step("radiosity", 0, 0);
  const auto build_start = Clock::now();
  const RadiositySystem system(cornell.bundle.scene, options, &occluders, steps.Stage("radiosity"));
  const double build_seconds = SecondsSince(build_start);
  const Scene& scene = cornell.bundle.scene;
  RadiositySolution reference;
  const Timing solve_seconds = TimeIt([&] { reference = system.Solve(scene, cornell.rho); }, s.min_seconds);

  Table table;
  table.notes = {
      "Cornell box (fixtures/cornell, true reflectances), " + std::to_string(system.size()) +
          " elements of " + Fmt(1e3 * options.mesh.element_size, "%.1f") +
          " mm, ray-cast form factors built once in " + Fmt(build_seconds, "%.3f") + " s (not counted)",
      "reference: Gauss-Seidel (RadiositySystem::Solve, max |dB| <= 1e-7 max B) after " +
          std::to_string(reference.iterations) + " sweeps in " + Fmt(solve_seconds, "%.4e") + " s",
      "progressive refinement (RadiositySystem::Shoot): the element of largest unshot power shot N "
      "times, then the irradiance gathered once (counted)",
      "error: area-weighted relative RMS of B over the elements against the reference",
      "hierarchical radiosity: hierarchical.csv (on the chart: its whole solve, its own form factors "
      "included)"};
  table.columns = {
      "method",     "shots", "seconds", "relative_rms_error", "unshot_fraction", "time_ratio_vs_solve",
      "cpu_seconds"};
  table.rows.push_back({"gauss_seidel_reference", std::to_string(reference.iterations) + " sweeps",
                        Fmt(solve_seconds, "%.4e"), "0", "", "1", Fmt(solve_seconds.cpu, "%.4e")});
  std::vector<int> shots;
  for (int k = 1; k <= 8 * system.size(); k *= 2) shots.push_back(k);
  ChartSeries series;
  series.name = "progressive refinement (shots)";
  nlohmann::json rows = nlohmann::json::array();
  double error_at_n = 0, seconds_at_n = 0;
  int shots_at_n = 0;
  int first_under_1pct = -1;
  for (size_t k = 0; k < shots.size(); ++k) {
    steps.Step("radiosity", k + 1, shots.size());
    RadiositySolution shot;
    const Timing seconds =
        TimeIt([&] { shot = system.Shoot(scene, cornell.rho, 0.0, shots[k]); }, s.min_seconds);
    const double error = RelativeRms(system.mesh(), shot.B, reference.B);
    table.rows.push_back({"progressive_refinement", std::to_string(shots[k]), Fmt(seconds, "%.4e"),
                          Fmt(error, "%.3e"), Fmt(shot.residual, "%.3e"),
                          Fmt(seconds / solve_seconds, "%.3f"), Fmt(seconds.cpu, "%.4e")});
    rows.push_back({{"shots", shots[k]},
                    {"seconds", seconds.wall},
                    {"cpu_seconds", seconds.cpu},
                    {"relative_rms_error", error}});
    series.x.push_back(seconds);
    series.y.push_back(error);
    if (first_under_1pct < 0 && error < 0.01) first_under_1pct = int(k);
    if (shots[k] <= system.size()) error_at_n = error, seconds_at_n = seconds, shots_at_n = shots[k];
  }
  const Section hierarchical =
      Hierarchical(s, machine, cornell, system, reference, occluders, solve_seconds, steps);
  Chart chart;
  chart.title = "Radiosity: error vs time against Gauss-Seidel (Cornell box)";
  chart.x_label = "seconds (progressive: N shots, 1 to " + std::to_string(shots.back()) +
                  ", and the final gather; hierarchical: the whole solve)";
  chart.y_label = "relative RMS error of B";
  chart.notes = {std::to_string(system.size()) + " elements; reference: Gauss-Seidel, " +
                     Fmt(1e3 * solve_seconds, "%.3g") + " ms, after form factors of " +
                     Fmt(build_seconds, "%.2f") +
                     " s (progressive refinement reuses them; the hierarchy computes its own)",
                 machine.Line()};
  chart.series.push_back(series);
  chart.series.push_back(HierarchicalSeries(hierarchical));
  chart.x_marks = {{solve_seconds, "Gauss-Seidel solve (the reference)"}};

  Section out;
  out.files = {{"radiosity.csv", table.Text(machine, s.quick)}, {"radiosity.svg", LogLogSvg(chart)}};
  out.files.insert(out.files.end(), hierarchical.files.begin(), hierarchical.files.end());
  out.summary = {{"elements", system.size()},
                 {"form_factor_seconds", build_seconds},
                 {"solve_seconds", solve_seconds.wall},
                 {"solve_cpu_seconds", solve_seconds.cpu},
                 {"solve_iterations", reference.iterations},
                 {"progressive", rows},
                 {"hierarchical", hierarchical.summary}};
  out.lines.push_back("radiosity     Cornell " + std::to_string(system.size()) + " elements: Gauss-Seidel " +
                      Fmt(1e3 * solve_seconds, "%.3g") + " ms (" + std::to_string(reference.iterations) +
                      " sweeps); progressive refinement " + Fmt(100 * error_at_n, "%.3g") + "% after " +
                      std::to_string(shots_at_n) + " shots in " + Fmt(1e3 * seconds_at_n, "%.3g") + " ms");
  if (first_under_1pct >= 0)
    out.lines.push_back("              under 1% from " + std::to_string(shots[first_under_1pct]) +
                        " shots (" + Fmt(1e3 * series.x[first_under_1pct], "%.3g") + " ms, x" +
                        Fmt(series.x[first_under_1pct] / solve_seconds, "%.2f") + " the solve)");
  out.lines.insert(out.lines.end(), hierarchical.lines.begin(), hierarchical.lines.end());
  return out;
}

// A camera like `camera` with `scale` times its pixels across (same field of view).
Camera Scaled(const Camera& camera, double scale) {
  Camera c = camera;
  c.width = std::max(1, int(std::lround(camera.width * scale)));
  c.height = std::max(1, int(std::lround(camera.height * scale)));
  const double sx = double(c.width) / camera.width, sy = double(c.height) / camera.height;
  c.fx *= sx, c.fy *= sy;
  c.cx = (camera.cx + 0.5) * sx - 0.5, c.cy = (camera.cy + 0.5) * sy - 0.5;
  return c;
}

Section Scaling(const BenchSettings& s, const Machine& machine, const Cornell& cornell, Steps& steps) {
  const Scene& scene = cornell.bundle.scene;
  const TagSet* tags = cornell.bundle.tags ? &*cornell.bundle.tags : nullptr;
  const RayCaster occluders(scene);
  Section out;

  // Time vs elements: the form-factor matrix (ray cast) and one Gauss-Seidel solve.
  const std::vector<int> divisions =
      s.quick ? std::vector<int>{4, 6, 8, 12} : std::vector<int>{4, 6, 8, 12, 16, 24};
  Table elements;
  elements.notes = {"Cornell box at element sizes of extent / D (extent " + Fmt(cornell.extent, "%.3f") +
                        " m; recover's default D = 16): ray-cast form factors (RadiositySystem, TBB over " +
                        std::to_string(machine.cores) + " cores) and one Gauss-Seidel solve",
                    "slope: least squares of log10 seconds on log10 elements over the rows of the series"};
  elements.columns = {"series", "divisions", "element_size_m", "elements", "seconds", "slope"};
  ChartSeries form_factors{"form factors (ray cast)", {}, {}, true, true};
  ChartSeries solve{"Gauss-Seidel solve", {}, {}, true, true};
  std::vector<double> element_size;
  for (size_t k = 0; k < divisions.size(); ++k) {
    steps.Step("scaling", k, divisions.size() + 4);
    RadiosityOptions options;
    options.mesh.element_size = cornell.extent / divisions[k];
    std::unique_ptr<RadiositySystem> system;
    const double build = TimeIt(
        [&] {
          system = std::make_unique<RadiositySystem>(scene, options, &occluders, steps.Stage("scaling"));
        },
        s.min_seconds);
    const double solve_time = TimeIt([&] { system->Solve(scene, cornell.rho); }, s.min_seconds);
    element_size.push_back(options.mesh.element_size);
    form_factors.x.push_back(system->size()), form_factors.y.push_back(build);
    solve.x.push_back(system->size()), solve.y.push_back(solve_time);
  }
  const double ff_slope = FitPowerLaw(form_factors.x, form_factors.y).slope;
  const double solve_slope = FitPowerLaw(solve.x, solve.y).slope;
  for (const auto& [series, slope, name] :
       {std::tuple{&form_factors, ff_slope, "form_factors"}, std::tuple{&solve, solve_slope, "solve"}})
    for (size_t k = 0; k < divisions.size(); ++k)
      elements.rows.push_back({name, std::to_string(divisions[k]), Fmt(element_size[k], "%.4f"),
                               Fmt(series->x[k], "%.0f"), Fmt(series->y[k], "%.4e"), Fmt(slope, "%.3f")});
  elements.notes.push_back("fitted slopes: form_factors " + Fmt(ff_slope, "%.3f") + ", solve " +
                           Fmt(solve_slope, "%.3f"));
  Chart element_chart;
  element_chart.title = "Scaling: time vs elements (Cornell box)";
  element_chart.x_label = "elements";
  element_chart.y_label = "seconds";
  element_chart.notes = {"dashed: the fitted power law", machine.Line()};
  element_chart.series = {form_factors, solve};

  // Time vs pixels: the view's pixel geometry (each pixel's primary hit,
  // element, and the emitter form factors with 4^2 shadow rays: what render
  // and recover build per view) and the re-render from it (per-pixel
  // arithmetic, the inverse's inner loop) at several resolutions.
  RadiosityOptions options;
  options.mesh.element_size = cornell.extent / 8;
  const RadiositySystem system(scene, options, &occluders, steps.Stage("scaling"));
  const SyntheticOptions synthetic;
  const SurfaceTracer tracer(scene, tags, system, synthetic);
  const RadiositySolution solution = system.Solve(scene, cornell.rho);
  const auto emission = system.Emission(scene, nullptr);
  const std::vector<Eigen::Vector3d> ke = scene.KnownKe();
  const auto vertex = VertexValues(system.mesh(), IndirectIrradiance(system, solution, emission));
  const std::vector<double> scales =
      s.quick ? std::vector<double>{0.25, 0.5, 1} : std::vector<double>{0.25, 0.5, 1, 2};
  Table pixels;
  pixels.notes = {
      "Cornell box's view (" + std::to_string(cornell.bundle.camera->camera.width) + "x" +
          std::to_string(cornell.bundle.camera->camera.height) + " native) at scaled resolutions, " +
          std::to_string(system.size()) + " elements",
      "pixel_geometry: SurfaceTracer::TraceCamera (primary hit, element, emitter form factors with " +
          std::to_string(synthetic.emitter_samples * synthetic.emitter_samples) +
          " shadow rays per emitter polygon; TBB)",
      "rerender: PixelIrradiance + RenderSynthetic from that geometry (the inverse's inner loop)",
      "slope: least squares of log10 seconds on log10 pixels over the rows of the series"};
  pixels.columns = {"series", "width", "height", "pixels", "seconds", "slope"};
  ChartSeries geometry{"pixel geometry (rays)", {}, {}, true, true};
  ChartSeries rerender{"re-render (arithmetic)", {}, {}, true, true};
  std::vector<std::pair<int, int>> sizes;
  for (size_t k = 0; k < scales.size(); ++k) {
    steps.Step("scaling", divisions.size() + k, divisions.size() + 4);
    const Camera camera = Scaled(cornell.bundle.camera->camera, scales[k]);
    PixelGeometry g;
    const double trace =
        TimeIt([&] { g = tracer.TraceCamera(camera, *cornell.bundle.KnownPose(), steps.Stage("scaling")); },
               s.min_seconds);
    const double render = TimeIt(
        [&] {
          const auto irradiance = PixelIrradiance(g, vertex, ke);
          RenderSynthetic(scene, tags, system, g, irradiance, cornell.rho, ke);
        },
        s.min_seconds);
    sizes.emplace_back(camera.width, camera.height);
    geometry.x.push_back(double(camera.width) * camera.height), geometry.y.push_back(trace);
    rerender.x.push_back(double(camera.width) * camera.height), rerender.y.push_back(render);
  }
  const double geometry_slope = FitPowerLaw(geometry.x, geometry.y).slope;
  const double render_slope = FitPowerLaw(rerender.x, rerender.y).slope;
  for (const auto& [series, slope, name] : {std::tuple{&geometry, geometry_slope, "pixel_geometry"},
                                            std::tuple{&rerender, render_slope, "rerender"}})
    for (size_t k = 0; k < scales.size(); ++k)
      pixels.rows.push_back({name, std::to_string(sizes[k].first), std::to_string(sizes[k].second),
                             Fmt(series->x[k], "%.0f"), Fmt(series->y[k], "%.4e"), Fmt(slope, "%.3f")});
  pixels.notes.push_back("fitted slopes: pixel_geometry " + Fmt(geometry_slope, "%.3f") + ", rerender " +
                         Fmt(render_slope, "%.3f"));
  Chart pixel_chart;
  pixel_chart.title = "Scaling: time vs pixels (Cornell box's view)";
  pixel_chart.x_label = "pixels";
  pixel_chart.y_label = "seconds";
  pixel_chart.notes = {"dashed: the fitted power law; " + std::to_string(system.size()) + " elements",
                       machine.Line()};
  pixel_chart.series = {geometry, rerender};

  out.files = {{"scaling_elements.csv", elements.Text(machine, s.quick)},
               {"scaling_elements.svg", LogLogSvg(element_chart)},
               {"scaling_pixels.csv", pixels.Text(machine, s.quick)},
               {"scaling_pixels.svg", LogLogSvg(pixel_chart)}};
  out.summary = {{"elements",
                  {{"elements", form_factors.x},
                   {"form_factor_seconds", form_factors.y},
                   {"solve_seconds", solve.y},
                   {"form_factor_slope", ff_slope},
                   {"solve_slope", solve_slope}}},
                 {"pixels",
                  {{"pixels", geometry.x},
                   {"pixel_geometry_seconds", geometry.y},
                   {"rerender_seconds", rerender.y},
                   {"pixel_geometry_slope", geometry_slope},
                   {"rerender_slope", render_slope}}}};
  out.lines.push_back("scaling       vs elements (" + Fmt(form_factors.x.front(), "%.0f") + " to " +
                      Fmt(form_factors.x.back(), "%.0f") + "): form factors slope " + Fmt(ff_slope, "%.2f") +
                      ", solve slope " + Fmt(solve_slope, "%.2f"));
  out.lines.push_back("              vs pixels (" + Fmt(geometry.x.front(), "%.0f") + " to " +
                      Fmt(geometry.x.back(), "%.0f") + "): pixel geometry slope " +
                      Fmt(geometry_slope, "%.2f") + " (" + Fmt(geometry.y.back(), "%.3g") +
                      " s at the largest), re-render slope " + Fmt(render_slope, "%.2f"));
  return out;
}

// ---------------------------------------------------------------- item 6
Section Detection(const BenchSettings& s, const Machine& machine, Steps& steps) {
  const std::filesystem::path photo_path = s.fixtures / "room_diffuse/bundle/frames/frame0.png";
  const GreyImage photo = ReadGreyImage(photo_path, photo_path.string());
  const cv::Mat native(photo.height, photo.width, CV_8UC1, const_cast<uint8_t*>(photo.pixels.data()));
  const std::vector<double> scales =
      s.quick ? std::vector<double>{0.5, 1, 2} : std::vector<double>{0.5, 0.75, 1, 1.5, 2, 3};
  const std::vector<double> decimations = {1, 2, 4};
  Table table;
  table.notes = {"the diffuse room's photo (fixtures/room_diffuse frame0.png, " +
                     std::to_string(photo.width) + "x" + std::to_string(photo.height) +
                     ", four tags of 30-45 px) resized by OpenCV (area down, "
                     "bilinear up); lumiere's TagDetector (libapriltag tag36h11), one thread",
                 "time_ratio: seconds over decimation 1's at the same resolution in this run"};
  table.columns = {"scale",      "width",   "height",     "pixels",
                   "decimation", "seconds", "tags_found", "time_ratio_vs_dec1",
                   "cpu_seconds"};
  std::vector<ChartSeries> series;
  for (double d : decimations) series.push_back({"decimation " + Fmt(d, "%g"), {}, {}, true, true});
  nlohmann::json rows = nlohmann::json::array();
  std::vector<std::string> lines;
  size_t step = 0;
  for (double scale : scales) {
    cv::Mat resized;
    cv::resize(native, resized, cv::Size(), scale, scale, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    GreyImage image;
    image.width = resized.cols, image.height = resized.rows;
    image.pixels.assign(resized.data, resized.data + size_t(resized.cols) * resized.rows);
    double dec1 = 0;
    for (size_t k = 0; k < decimations.size(); ++k) {
      steps.Step("detection", step++, scales.size() * decimations.size());
      TagDetectorOptions options;
      options.decimate = decimations[k];
      const TagDetector detector(options);
      size_t found = 0;
      const Timing seconds = TimeIt([&] { found = detector.Detect(image).size(); }, s.min_seconds);
      if (k == 0) dec1 = seconds;
      const double pixels = double(image.width) * image.height;
      table.rows.push_back({Fmt(scale, "%g"), std::to_string(image.width), std::to_string(image.height),
                            Fmt(pixels, "%.0f"), Fmt(decimations[k], "%g"), Fmt(seconds, "%.4e"),
                            std::to_string(found), Fmt(seconds / dec1, "%.3f"), Fmt(seconds.cpu, "%.4e")});
      rows.push_back({{"width", image.width},
                      {"height", image.height},
                      {"decimation", decimations[k]},
                      {"seconds", seconds.wall},
                      {"cpu_seconds", seconds.cpu},
                      {"tags_found", found}});
      series[k].x.push_back(pixels), series[k].y.push_back(seconds);
      if (scale == 1)
        lines.push_back("decimation " + Fmt(decimations[k], "%g") + " " + Fmt(1e3 * seconds, "%.3g") +
                        " ms (" + std::to_string(found) + " tags)");
    }
  }
  std::string slopes;
  for (const ChartSeries& c : series)
    slopes += (slopes.empty() ? "" : ", ") + c.name + " " + Fmt(FitPowerLaw(c.x, c.y).slope, "%.3f");
  table.notes.push_back("fitted slopes of log10 seconds on log10 pixels: " + slopes);
  Chart chart;
  chart.title = "Tag detection: time vs resolution and decimation";
  chart.x_label = "pixels";
  chart.y_label = "seconds per image";
  chart.notes = {"tags found per run in detection.csv; dashed: the fitted power law", machine.Line()};
  chart.series = series;

  Section out;
  out.files = {{"detection.csv", table.Text(machine, s.quick)}, {"detection.svg", LogLogSvg(chart)}};
  out.summary = rows;
  std::string line =
      "detection     " + std::to_string(photo.width) + "x" + std::to_string(photo.height) + ": ";
  for (size_t i = 0; i < lines.size(); ++i) line += (i ? ", " : "") + lines[i];
  out.lines.push_back(line);
  return out;
}

// ---------------------------------------------------------------- item 3
// Forward rendering against Blender Cycles on the Cornell view (issue 5's
// speed goal): each lumiere setting's whole render (form factors or the
// hierarchy, the view's pixel geometry, the solve, the image) timed in this
// process, the defaults also as whole `lumiere render` processes, and Cycles
// at several sample counts (fixtures/blender/bench_cycles.py: the fixture's
// own scene description, its render call timed inside Blender), every image
// scored against the fixture's 2048-spp frame by one metric
// (bench/forward_error.h, as tests/forward_vs_cycles_test.cpp).

// A temporary folder, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "lumiere-bench-XXXXXX").string();
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("cannot make a temporary folder " + pattern);
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

std::optional<std::filesystem::path> FindOnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream folders(path ? path : "");
  for (std::string folder; std::getline(folders, folder, ':');) {
    if (folder.empty()) continue;
    const std::filesystem::path candidate = std::filesystem::path(folder) / name;
    std::error_code e;
    if (std::filesystem::is_regular_file(candidate, e) && ::access(candidate.c_str(), X_OK) == 0)
      return candidate;
  }
  return std::nullopt;
}

// What a failed child said last: the last non-empty line of its log, and
// the last line before it that names an error (a Python exception under
// Blender's "script failed").
std::string LastLine(const std::filesystem::path& log) {
  std::ifstream in(log);
  std::string last, error;
  for (std::string line; std::getline(in, line);) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (!last.empty() && (last.find("Error") != std::string::npos || last.find("error") != std::string::npos))
      error = last;
    last = line;
  }
  return error.empty() ? last : error + " / " + last;
}

// One child process: its exit, wall time from spawn to exit, and CPU time
// (user + system, all its threads, from wait4).
struct ChildRun {
  bool ok = false;
  std::string failure;  // why not ok
  Timing seconds;
};

// This process's environment ("NAME=value" entries).
std::vector<std::string> Environment() {
  std::vector<std::string> out;
  for (char** e = environ; *e; ++e) out.push_back(*e);
  return out;
}

// The environment without the caller's Python: Blender runs its own (as
// fixtures/generate: no PYTHONPATH, PYTHONHOME, PYENV_VERSION), and also no
// virtualenv and no PATH folder of pyenv or a virtualenv, from which the
// Python embedded in Debian's Blender takes its prefix (a test run by
// pyenv's python3 put pyenv's 3.11 first on PATH, and Blender lost numpy).
std::vector<std::string> EnvironmentWithoutPython() {
  std::vector<std::string> roots;
  for (const char* name : {"PYENV_ROOT", "VIRTUAL_ENV"})
    if (const char* root = std::getenv(name); root && *root) roots.push_back(root);
  std::vector<std::string> out;
  for (const std::string& entry : Environment()) {
    const std::string name = entry.substr(0, entry.find('='));
    if (name == "PYTHONPATH" || name == "PYTHONHOME" || name == "PYENV_VERSION" || name == "VIRTUAL_ENV")
      continue;
    if (name != "PATH") {
      out.push_back(entry);
      continue;
    }
    std::stringstream folders(entry.substr(5));
    std::string path;
    for (std::string folder; std::getline(folders, folder, ':');)
      if (std::none_of(roots.begin(), roots.end(),
                       [&](const std::string& r) { return folder.rfind(r, 0) == 0; }))
        path += (path.empty() ? "" : ":") + folder;
    out.push_back("PATH=" + path);
  }
  return out;
}

// Runs `program` with `args` in `environment`, stdout and stderr into `log`. Waits in steps of 2 ms (the
// wall time's resolution) and asks `progress` every 50 ms: Ctrl-C kills the
// child and throws "cancelled".
ChildRun RunChild(const std::filesystem::path& program, const std::vector<std::string>& args,
                  std::vector<std::string> environment, const std::filesystem::path& log,
                  const Progress& progress) {
  std::vector<std::string> words = {program.string()};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv, envp;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  for (std::string& e : environment) envp.push_back(e.data());
  envp.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  ChildRun run;
  pid_t pid = 0;
  const auto start = Clock::now();
  const int spawned = ::posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    run.failure = "cannot start " + program.string() + ": " + std::strerror(spawned);
    return run;
  }
  int status = 0;
  rusage usage{};
  for (int polls = 0;;) {
    const pid_t done = ::wait4(pid, &status, WNOHANG, &usage);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) {
      run.failure = std::string("waiting for ") + program.string() + ": " + std::strerror(errno);
      return run;
    }
    if (progress && ++polls % 25 == 0 && !progress(0)) {  // every 50 ms
      ::kill(pid, SIGKILL);
      ::wait4(pid, &status, 0, &usage);
      throw std::runtime_error("cancelled");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  run.seconds.wall = SecondsSince(start);
  run.seconds.cpu = double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                    1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  run.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  if (!run.ok) {
    run.failure = program.filename().string() +
                  (WIFEXITED(status) ? " exited with status " + std::to_string(WEXITSTATUS(status))
                                     : " was killed by signal " + std::to_string(WTERMSIG(status)));
    const std::string last = LastLine(log);
    if (!last.empty()) run.failure += " (its last line: " + last + ")";
  }
  return run;
}

// A point of the comparison: one image, its error and its time.
struct ForwardPoint {
  std::string renderer;  // lumiere, cycles
  std::string
      series;  // raycast_elements, zbuffer, abuffer, hierarchical, emitter_samples, render_process, cycles
  std::string setting;  // for people
  double value = 0;     // the series' parameter: divisions D, cells, epsilon, k, samples
  int elements = 0;     // radiosity elements of the image's mesh (0 for Cycles)
  double error = 0;     // relative mean absolute radiance error
  Timing seconds;
  std::string timing;  // in_process, whole_process, cycles_render
  bool is_default = false;
};

// One setting of `lumiere render` (its defaults: ray casting, extent / 16,
// k = 4).
struct LumiereSetting {
  std::string series, setting;
  double value = 0;
  std::string method = "raycast";  // raycast, hemicube, abuffer, hierarchical (render's --method)
  int divisions = 16;              // element size extent / divisions
  int cells = 0;                   // hemicube cells, 0: the default
  double epsilon = HierarchicalOptions{}.epsilon;
  int emitter_samples =
      SyntheticOptions{}.emitter_samples;  // k: k^2 shadow rays per pixel and emitter polygon
  std::vector<std::string> render_args;    // more options for the whole-process `lumiere render`
};

// The image `lumiere render` makes for `setting`, composed as
// app/render_command.cpp composes it (ForwardModel; for hierarchical, the
// hierarchy's final gather at a regular mesh's elements, then the pixels).
Image RenderCornell(const Cornell& cornell, const Camera& camera, const LumiereSetting& setting,
                    int* elements, Steps& steps) {
  const Scene& scene = cornell.bundle.scene;
  const TagSet* tags = cornell.bundle.tags ? &*cornell.bundle.tags : nullptr;
  const Rigid3d cam_from_world = *cornell.bundle.KnownPose();
  ForwardOptions forward;
  forward.radiosity.mesh.element_size = cornell.extent / setting.divisions;
  forward.synthetic.emitter_samples = setting.emitter_samples;
  if (setting.method == "hierarchical") {
    HierarchicalOptions options;
    options.epsilon = setting.epsilon;
    const std::vector<Eigen::Vector3d> ke = scene.KnownKe();
    const RayCaster occluders(scene);
    const HierarchicalRadiosity solution(scene, cornell.rho, options, &occluders, &ke,
                                         steps.Stage("forward vs Cycles"));
    const Mesh mesh = BuildMesh(scene, forward.radiosity.mesh);
    const SurfaceTracer tracer(scene, tags, mesh, forward.synthetic);
    const PixelGeometry pixels = tracer.TraceCamera(camera, cam_from_world, steps.Stage("forward vs Cycles"));
    const auto indirect = solution.GatherIndirect(mesh, &occluders, options.visibility_samples);
    const auto irradiance = PixelIrradiance(pixels, VertexValues(mesh, indirect), ke);
    *elements = int(mesh.elements.size());
    return RenderSynthetic(scene, tags, mesh, pixels, irradiance, cornell.rho, ke);
  }
  forward.radiosity.method = ParseFormFactorMethod(setting.method);
  if (setting.cells > 0) forward.radiosity.hemicube_cells = setting.cells;
  const ForwardModel model(scene, tags, camera, cam_from_world, forward, steps.Stage("forward vs Cycles"));
  *elements = model.system().size();
  return model.Render(cornell.rho, model.SceneKe()).image;
}

std::vector<LumiereSetting> LumiereSettings(bool quick) {
  std::vector<LumiereSetting> out;
  for (int d : quick ? std::vector<int>{4, 8, 16} : std::vector<int>{4, 8, 12, 16, 24}) {
    LumiereSetting s;
    s.series = "raycast_elements", s.value = d, s.divisions = d;
    s.setting = "ray cast extent/" + std::to_string(d);
    out.push_back(s);
  }
  // --quick: the hemicubes on the mesh of extent / 8 (670 elements), a
  // tenth of the default mesh's cost.
  for (const char* method : {"hemicube", "abuffer"})
    for (int cells : quick ? std::vector<int>{64} : std::vector<int>{32, 64, 128}) {
      LumiereSetting s;
      s.series = std::string(method) == "hemicube" ? "zbuffer" : "abuffer";
      s.method = method, s.value = cells, s.cells = cells, s.divisions = quick ? 8 : 16;
      s.setting = (s.series == "zbuffer" ? "Z-buffer " : "A-buffer ") + std::to_string(cells) +
                  " cells extent/" + std::to_string(s.divisions);
      out.push_back(s);
    }
  for (double epsilon : quick ? std::vector<double>{1, 0.5} : std::vector<double>{2, 1, 0.5, 0.25}) {
    LumiereSetting s;
    s.series = "hierarchical", s.method = "hierarchical", s.value = epsilon, s.epsilon = epsilon;
    s.setting = "hierarchical epsilon " + Fmt(epsilon, "%g");
    out.push_back(s);
  }
  for (int k : quick ? std::vector<int>{1} : std::vector<int>{1, 2, 3}) {
    LumiereSetting s;
    s.series = "emitter_samples", s.value = k, s.emitter_samples = k;
    s.setting = "ray cast extent/16 k=" + std::to_string(k);
    out.push_back(s);
  }
  return out;
}

// Cycles' points, or why there are none.
struct CyclesRuns {
  std::vector<ForwardPoint> points;
  std::string skipped;  // empty: ran
  std::string blender, version;
  int threads = 0;
  Timing process;  // the whole Blender process (start-up, scene, every render, saving)
};

CyclesRuns RunCycles(const BenchSettings& s, const Camera& camera, const Image& reference,
                     double exposure_scale, const CountedPixels& counted, const std::vector<int>& samples,
                     double scale, Steps& steps) {
  CyclesRuns out;
  const std::optional<std::filesystem::path> blender = FindOnPath("blender");
  const std::filesystem::path script = s.fixtures / "blender/bench_cycles.py";
  if (!blender) {
    out.skipped = "blender not found on PATH";
    return out;
  }
  if (!std::filesystem::is_regular_file(script)) {
    out.skipped = script.string() + " not found";
    return out;
  }
  out.blender = blender->string();
  TempDir folder;
  std::string counts;
  for (int n : samples) counts += (counts.empty() ? "" : ",") + std::to_string(n);
  const ChildRun run = RunChild(
      *blender,
      {"-b", "--factory-startup", "--python-exit-code", "1", "-P", script.string(), "--", "--fixture",
       "cornell", "--samples", counts, "--scale", Fmt(scale, "%g"), "--out", folder.path().string()},
      EnvironmentWithoutPython(), folder.path() / "blender.log", steps.Stage("Cycles"));
  const std::filesystem::path doc_path = folder.path() / "cycles.json";
  if (!run.ok || !std::filesystem::is_regular_file(doc_path)) {
    out.skipped = run.ok ? "bench_cycles.py wrote no cycles.json" : run.failure;
    return out;
  }
  out.process = run.seconds;
  const nlohmann::json doc = ReadJsonFile(doc_path.string(), doc_path.string());
  out.version = doc.at("blender").get<std::string>();
  out.threads = doc.at("threads").get<int>();
  if (doc.at("width").get<int>() != camera.width || doc.at("height").get<int>() != camera.height) {
    out.skipped = "Cycles rendered " + std::to_string(doc.at("width").get<int>()) + "x" +
                  std::to_string(doc.at("height").get<int>()) + ", not the view's " +
                  std::to_string(camera.width) + "x" + std::to_string(camera.height);
    return out;
  }
  for (const nlohmann::json& r : doc.at("renders")) {
    const std::filesystem::path file = folder.path() / r.at("file").get<std::string>();
    Image image = ReadImageRgb(file, file.string());
    for (float& v : image.pixels) v = float(v / exposure_scale);  // stored exposure_scale x radiance
    ForwardPoint p;
    p.renderer = "cycles", p.series = "cycles", p.timing = "cycles_render";
    p.value = r.at("samples").get<int>();
    p.setting = "Cycles " + std::to_string(r.at("samples").get<int>()) + " spp";
    p.error = RelativeRadianceError(counted, image, reference, exposure_scale);
    p.seconds = {r.at("seconds").get<double>(), r.at("cpu_seconds").get<double>()};
    out.points.push_back(p);
  }
  return out;
}

// `lumiere render` of one setting as a child process of this executable,
// timed from spawn to exit (start-up, the bundle read, the EXR written), at
// `camera` through a registration.json. Its image is scored like the others
// (read back from the half-float EXR render writes).
std::optional<ForwardPoint> RenderProcess(const Cornell& cornell, const Camera& camera,
                                          const LumiereSetting& setting, const std::filesystem::path& bundle,
                                          const CountedPixels& counted, const Image& reference, Steps& steps,
                                          std::string* failure) {
  TempDir folder;
  const Scene& scene = cornell.bundle.scene;
  nlohmann::json objects = nlohmann::json::object();
  const std::vector<Eigen::Vector3d> ke = scene.KnownKe();
  auto rgb = [](const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
  for (size_t o = 0; o < scene.objects.size(); ++o)
    objects[scene.objects[o].name] =
        scene.ObjectEmits(scene.objects[o])
            ? nlohmann::json{{"model", "emitter"}, {"Ke", rgb(ke[o])}, {"rd", rgb(cornell.rho[o])}}
            : nlohmann::json{{"model", "diffuse"}, {"rd", rgb(cornell.rho[o])}};
  const Rigid3d pose = *cornell.bundle.KnownPose();
  nlohmann::json R = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) R.push_back({pose.R(r, 0), pose.R(r, 1), pose.R(r, 2)});
  const nlohmann::json registration = {{"camera",
                                        {{"width", camera.width},
                                         {"height", camera.height},
                                         {"fx", camera.fx},
                                         {"fy", camera.fy},
                                         {"cx", camera.cx},
                                         {"cy", camera.cy},
                                         {"distortion", camera.distortion}}},
                                       {"cam_from_world", {{"R", R}, {"t", rgb(pose.t)}}}};
  const std::filesystem::path materials = folder.path() / "materials.json";
  const std::filesystem::path registration_file = folder.path() / "registration.json";
  const std::filesystem::path image_file = folder.path() / "render.exr";
  WriteFileAtomic(materials, ToJsonText(nlohmann::json{{"objects", objects}}, 1) + "\n");
  WriteFileAtomic(registration_file, ToJsonText(registration, 1) + "\n");
  std::vector<std::string> args = {"render",         bundle.string(),
                                   "--materials",    materials.string(),
                                   "--registration", registration_file.string(),
                                   "--out",          image_file.string(),
                                   "--method",       setting.method,
                                   "--quiet"};
  if (setting.method == "hierarchical") args.insert(args.end(), {"--epsilon", Fmt(setting.epsilon, "%.17g")});
  args.insert(args.end(), setting.render_args.begin(), setting.render_args.end());
  const ChildRun run = RunChild(std::filesystem::read_symlink("/proc/self/exe"), args, Environment(),
                                folder.path() / "render.log", steps.Stage("forward vs Cycles"));
  if (!run.ok) {
    *failure = run.failure;
    return std::nullopt;
  }
  const nlohmann::json table = ReadJsonFile((folder.path() / "render.json").string(), "render.json");
  ForwardPoint p;
  p.renderer = "lumiere", p.series = "render_process", p.timing = "whole_process";
  p.setting = "lumiere render " + setting.setting + " (whole process)";
  p.value = setting.value != 0                 ? setting.value
            : setting.method == "hierarchical" ? setting.epsilon
                                               : setting.divisions;
  p.elements = table.at("elements").get<int>();
  p.error = RelativeRadianceError(counted, ReadImageRgb(image_file, image_file.string()), reference,
                                  cornell.exposure_scale);
  p.seconds = run.seconds;
  return p;
}

// The time at which a series of points in order of cost reaches `target`:
// the first point at or under it, interpolated on log error against log
// time from the point before; beyond the last point, extrapolated along the
// line of the last two.
// The same on the CPU times.
struct TimeToTarget {
  Timing seconds{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  std::string how;  // measured (the first point is under), interpolated, extrapolated; empty: not reached
};
TimeToTarget TimeToReach(const std::vector<ForwardPoint>& points, double target) {
  // log t linear in log error through (t_a, e_a) and (t_b, e_b).
  auto along = [&](double ta, double ea, double tb, double eb) {
    return ta * std::exp(std::log(target / ea) * std::log(tb / ta) / std::log(eb / ea));
  };
  auto between = [&](const ForwardPoint& a, const ForwardPoint& b, const char* how) {
    return TimeToTarget{{along(a.seconds.wall, a.error, b.seconds.wall, b.error),
                         along(a.seconds.cpu, a.error, b.seconds.cpu, b.error)},
                        how};
  };
  for (size_t k = 0; k < points.size(); ++k)
    if (points[k].error <= target) {
      if (k == 0) return {points[0].seconds, "measured"};
      return between(points[k - 1], points[k], "interpolated");
    }
  if (points.size() >= 2 && points.back().error < points[points.size() - 2].error)
    return between(points[points.size() - 2], points.back(), "extrapolated");
  return {};
}

Section ForwardVsCycles(const BenchSettings& s, const Machine& machine, const Cornell& cornell,
                        Steps& steps) {
  constexpr double kTarget = 0.03;  // issue 5's goal on the Cornell view
  // --quick: half the resolution (4x fewer pixels and rays, for Cycles too)
  // against the reference averaged over 2 x 2 pixels, which is what the
  // reference's box filter gives at that size.
  const int reduce = s.quick ? 2 : 1;
  const Camera camera = Scaled(cornell.bundle.camera->camera, 1.0 / reduce);
  const std::filesystem::path frame = s.fixtures / "cornell/bundle/frames/frame0.exr";
  const Image native = ReadImageRgb(frame, frame.string());
  const Image reference = reduce > 1 ? BoxDownsample(native, reduce) : native;
  const TagSet* tags = cornell.bundle.tags ? &*cornell.bundle.tags : nullptr;
  const CountedPixels counted =
      PixelsCounted(cornell.bundle.scene, tags, camera, *cornell.bundle.KnownPose());
  const size_t counted_pixels = size_t(std::count(counted.counted.begin(), counted.counted.end(), 1));

  std::vector<ForwardPoint> points;
  const std::vector<LumiereSetting> settings = LumiereSettings(s.quick);
  for (size_t k = 0; k < settings.size(); ++k) {
    steps.Step("forward vs Cycles", k, settings.size() + 3);
    const LumiereSetting& setting = settings[k];
    ForwardPoint p;
    p.renderer = "lumiere", p.series = setting.series, p.setting = setting.setting, p.value = setting.value;
    p.timing = "in_process";
    p.is_default = setting.series == "raycast_elements" && setting.divisions == LumiereSetting{}.divisions;
    Image image;
    p.seconds =
        TimeIt([&] { image = RenderCornell(cornell, camera, setting, &p.elements, steps); }, s.min_seconds);
    p.error = RelativeRadianceError(counted, image, reference, cornell.exposure_scale);
    points.push_back(p);
  }
  // The defaults of both solvers as whole processes, and issue 5's speed
  // setting (docs/forward.md, "Synthetic image": 6 cm elements, one ray for
  // far pairs under 0.003, 2 x 2 points for the emitters' pairs, the
  // differential form factor beyond 8 element sizes).
  std::vector<std::string> process_failures;
  for (const char* method : {"raycast", "hierarchical", "speed"}) {
    steps.Step("forward vs Cycles", settings.size() + (method[0] == 'h') + 2 * (method[0] == 's'),
               settings.size() + 3);
    LumiereSetting setting;
    setting.method = method[0] == 'h' ? "hierarchical" : "raycast";
    setting.setting = method[0] == 'r'   ? "ray cast extent/16"
                      : method[0] == 'h' ? "hierarchical epsilon " + Fmt(setting.epsilon, "%g")
                                         : "ray cast 0.06 m (issue 5's speed setting)";
    if (method[0] == 's') setting.value = 0.06;
    if (method[0] == 's')
      setting.render_args = {"--element-size",         "0.06", "--single-ray-below", "0.003",
                             "--emitter-pair-samples", "2",    "--far-factor",       "8"};
    std::string failure;
    if (auto p = RenderProcess(cornell, camera, setting, s.fixtures / "cornell/bundle", counted, reference,
                               steps, &failure))
      points.push_back(*p);
    else
      process_failures.push_back(std::string(method) + ": " + failure);
  }
  // Cycles' error falls as samples^-1/2 until the reference's own noise
  // (2048 samples) shows: 3% lies between 256 and 512 at the native size.
  const std::vector<int> samples = s.quick ? std::vector<int>{16, 64} : std::vector<int>{16, 64, 256, 512};
  const CyclesRuns cycles =
      RunCycles(s, camera, reference, cornell.exposure_scale, counted, samples, 1.0 / reduce, steps);
  points.insert(points.end(), cycles.points.begin(), cycles.points.end());

  // The headline: each renderer's time to reach kTarget.
  const ForwardPoint* fastest = nullptr;  // lumiere's cheapest in-process point at or under kTarget
  for (const ForwardPoint& p : points)
    if (p.renderer == "lumiere" && p.timing == "in_process" && p.error <= kTarget &&
        (!fastest || p.seconds.wall < fastest->seconds.wall))
      fastest = &p;
  const TimeToTarget cycles_time = TimeToReach(cycles.points, kTarget);
  const bool both = fastest && !cycles_time.how.empty();
  const double ratio =
      both ? cycles_time.seconds.wall / fastest->seconds.wall : std::numeric_limits<double>::quiet_NaN();
  const double cpu_ratio =
      both ? cycles_time.seconds.cpu / fastest->seconds.cpu : std::numeric_limits<double>::quiet_NaN();

  Table table;
  table.notes = {
      "the Cornell box's view (fixtures/cornell, known pose, true reflectances) at " +
          std::to_string(camera.width) + "x" + std::to_string(camera.height) +
          (reduce > 1 ? " (--quick: half the native 512x512; the reference averaged over 2 x 2 pixels, which "
                        "its box "
                        "pixel filter gives at this size)"
                      : " (native)"),
      "reference: the fixture's frame0.exr (Cycles, 2048 samples per pixel, seed 1); relative_error: "
      "relative mean "
      "absolute radiance error sum |L - L_ref| / sum L_ref over the RGB of the " +
          std::to_string(counted_pixels) +
          " counted pixels (usable pixels, contours +- 1 px, emitters and tags left out; "
          "bench/forward_error.h, as "
          "tests/forward_vs_cycles_test.cpp)",
      "lumiere in_process: the whole render in this process (form factors or the hierarchy, the view's pixel "
      "geometry, the solve, the image; TBB over " +
          std::to_string(machine.cores) +
          " cores, the hierarchy's refinement on one thread); value: element size extent / D, hemicube "
          "cells, "
          "epsilon, or k (--emitter-samples: about k^2 shadow rays per pixel and emitter polygon, shared "
          "among its "
          "triangles); the defaults are D = 16, k = 4, 64 cells, epsilon 0.5" +
          (s.quick ? std::string("; --quick: the hemicubes at D = 8") : std::string()) +
          "; the default row (default = 1) is ray casting at D = 16, k = 4, also the k = 4 point of "
          "emitter_samples",
      "lumiere whole_process: `lumiere render` as a child process, spawn to exit (start-up, bundle read, EXR "
      "written), the camera passed as a registration.json; cpu_seconds: the child's user + system time",
      cycles.skipped.empty()
          ? "cycles: Blender " + cycles.version + " Cycles (CPU, " + std::to_string(cycles.threads) +
                " threads), fixtures/blender/bench_cycles.py: the fixture's own scene (render.py "
                "build_scene), seed "
                "2; seconds: bpy.ops.render.render() alone, without Blender's start-up; cpu_seconds: "
                "Blender's CPU "
                "time over it; the whole Blender process (start-up, scene, every render, saving) took " +
                Fmt(cycles.process.wall, "%.2f") + " s"
          : "cycles: skipped: " + cycles.skipped};
  for (const std::string& f : process_failures) table.notes.push_back("render_process failed: " + f);
  std::string headline = "time to reach " + Fmt(100 * kTarget, "%g") + "%: lumiere ";
  headline += fastest ? Fmt(fastest->seconds.wall, "%.3g") + " s (" + fastest->setting + ", in-process)"
                      : "not reached";
  headline += ", Cycles ";
  headline += !cycles.skipped.empty()   ? "skipped"
              : cycles_time.how.empty() ? "not reached"
                                        : Fmt(cycles_time.seconds.wall, "%.3g") + " s (" + cycles_time.how +
                                              " on log error vs log time)";
  if (std::isfinite(ratio))
    headline += "; ratio Cycles / lumiere " + Fmt(ratio, "%.3g") +
                " (CPU time: " + Fmt(cycles_time.seconds.cpu, "%.3g") + " s / " +
                Fmt(fastest->seconds.cpu, "%.3g") + " s, " + Fmt(cpu_ratio, "%.3g") + ")";
  table.notes.push_back(headline);
  table.columns = {"renderer", "series",         "setting", "value",       "width",  "height",
                   "elements", "relative_error", "seconds", "cpu_seconds", "timing", "default"};
  nlohmann::json rows = nlohmann::json::array();
  for (const ForwardPoint& p : points) {
    table.rows.push_back({p.renderer, p.series, p.setting, Fmt(p.value, "%g"), std::to_string(camera.width),
                          std::to_string(camera.height), std::to_string(p.elements), Fmt(p.error, "%.4e"),
                          Fmt(p.seconds.wall, "%.4e"), Fmt(p.seconds.cpu, "%.4e"), p.timing,
                          p.is_default ? "1" : "0"});
    rows.push_back({{"renderer", p.renderer},
                    {"series", p.series},
                    {"setting", p.setting},
                    {"value", p.value},
                    {"elements", p.elements},
                    {"relative_error", p.error},
                    {"seconds", p.seconds.wall},
                    {"cpu_seconds", p.seconds.cpu},
                    {"timing", p.timing},
                    {"default", p.is_default}});
  }

  Chart chart;
  chart.title = "Forward rendering vs Blender Cycles: error vs time (Cornell view, " +
                std::to_string(camera.width) + "x" + std::to_string(camera.height) + ")";
  chart.x_label = "seconds (lumiere: the whole render; Cycles: its render call, without Blender's start-up)";
  chart.y_label = "relative mean absolute radiance error";
  chart.notes = {
      "against the fixture's 2048-spp Cycles frame; issue 5's target: " + Fmt(100 * kTarget, "%g") + "%; " +
          (cycles.skipped.empty() ? "Cycles: 16 to " + std::to_string(samples.back()) + " spp"
                                  : "Cycles skipped: " + cycles.skipped),
      machine.Line()};
  const std::vector<std::pair<std::string, std::string>> names = {
      {"raycast_elements", "ray cast (element size extent / D)"},
      {"zbuffer", "Z-buffer hemicube (cells)"},
      {"abuffer", "A-buffer hemicube (cells)"},
      {"hierarchical", "hierarchical (epsilon)"},
      {"emitter_samples", "shadow rays per pixel (k^2)"},
      {"render_process", "lumiere render, whole process (defaults)"},
      {"cycles", "Blender Cycles (samples per pixel)"}};
  const ForwardPoint* default_point = nullptr;
  for (const ForwardPoint& p : points)
    if (p.is_default) default_point = &p;
  for (const auto& [series, name] : names) {
    ChartSeries c;
    c.name = name;
    c.line = series != "render_process";
    c.show_slope = series == "cycles";
    for (const ForwardPoint& p : points)
      if (p.series == series) c.x.push_back(p.seconds.wall), c.y.push_back(p.error);
    if (series == "emitter_samples" && default_point)  // k = 4 is the default row
      c.x.push_back(default_point->seconds.wall), c.y.push_back(default_point->error);
    if (!c.x.empty()) chart.series.push_back(c);
  }

  Section out;
  out.files = {{"forward_vs_cycles.csv", table.Text(machine, s.quick)},
               {"forward_vs_cycles.svg", LogLogSvg(chart)}};
  out.summary = {
      {"width", camera.width},
      {"height", camera.height},
      {"counted_pixels", counted_pixels},
      {"target", kTarget},
      {"points", rows},
      {"cycles", cycles.skipped.empty() ? nlohmann::json{{"ran", true},
                                                         {"blender", cycles.blender},
                                                         {"version", cycles.version},
                                                         {"threads", cycles.threads},
                                                         {"process_seconds", cycles.process.wall}}
                                        : nlohmann::json{{"ran", false}, {"skipped", cycles.skipped}}},
      {"lumiere_seconds_to_target", fastest ? nlohmann::json(fastest->seconds.wall) : nlohmann::json()},
      {"lumiere_setting_to_target", fastest ? nlohmann::json(fastest->setting) : nlohmann::json()},
      {"lumiere_cpu_seconds_to_target", fastest ? nlohmann::json(fastest->seconds.cpu) : nlohmann::json()},
      {"cycles_seconds_to_target",
       cycles_time.how.empty() ? nlohmann::json() : nlohmann::json(cycles_time.seconds.wall)},
      {"cycles_cpu_seconds_to_target",
       cycles_time.how.empty() ? nlohmann::json() : nlohmann::json(cycles_time.seconds.cpu)},
      {"cycles_to_target_how", cycles_time.how},
      {"ratio_cycles_over_lumiere", std::isfinite(ratio) ? nlohmann::json(ratio) : nlohmann::json()},
      {"cpu_ratio_cycles_over_lumiere",
       std::isfinite(cpu_ratio) ? nlohmann::json(cpu_ratio) : nlohmann::json()}};
  std::string line = "forward       Cornell " + std::to_string(camera.width) + "x" +
                     std::to_string(camera.height) + " vs its 2048-spp frame: ";
  if (default_point)
    line += "lumiere default " + Fmt(100 * default_point->error, "%.3g") + "% in " +
            Fmt(default_point->seconds.wall, "%.3g") + " s";
  for (const ForwardPoint& p : points)
    if (p.series == "render_process" && p.value == LumiereSetting{}.divisions)
      line += " (whole process " + Fmt(p.seconds.wall, "%.3g") + " s)";
  out.lines.push_back(line);
  std::string cycles_line = "              Cycles: ";
  if (!cycles.skipped.empty()) cycles_line += "skipped, " + cycles.skipped;
  for (size_t k = 0; k < cycles.points.size(); ++k)
    cycles_line += (k ? ", " : "") + Fmt(cycles.points[k].value, "%g") + " spp " +
                   Fmt(100 * cycles.points[k].error, "%.3g") + "% in " +
                   Fmt(cycles.points[k].seconds.wall, "%.3g") + " s";
  out.lines.push_back(cycles_line);
  out.lines.push_back("              " + headline);
  return out;
}

// ---------------------------------------------------------------- item 4
// Recovery accuracy against `recover --budget` (core/budget.h), per rung:
// whole `lumiere recover` processes (the budget counts the process start),
// each result scored against the fixture's truth.json.
struct BudgetPoint {
  std::string fixture, budget;  // budget: seconds, or "none" (the defaults)
  Timing seconds;
  nlohmann::json plan;  // materials.json's lumiere.budget
  double diffuse_rd_rms = std::numeric_limits<double>::quiet_NaN(), mirror_rs_error = diffuse_rd_rms,
         ward_alpha_error = diffuse_rd_rms;
  int right_rungs = 0, ladder_objects = 0;  // objects whose model is their truth's type, of those with one
};

// The errors per rung of a materials.json against the truth: the diffuse
// objects' rd RMS, the mirrors' largest rs error (specular and
// diffuse_specular, all channels) and the isotropic Ward's largest relative
// alpha error, each over the objects recovered on their true rung.
void ScoreRungs(const nlohmann::json& objects, const nlohmann::json& truth, BudgetPoint* p) {
  double squares = 0, rs = -1, alpha = -1;
  int channels = 0;
  for (const auto& [name, t] : truth.items()) {
    const std::string type = t.at("type").get<std::string>();
    if (type == "emitter" || !objects.contains(name)) continue;
    const nlohmann::json& o = objects.at(name);
    const std::string model = o.at("model").get<std::string>();
    if (model == "unobserved") continue;
    ++p->ladder_objects;
    if (model != type) continue;
    ++p->right_rungs;
    if (type == "diffuse")
      for (int c = 0; c < 3; ++c) {
        const double e = o.at("rd")[c].get<double>() - t.at("rd")[c].get<double>();
        squares += e * e, ++channels;
      }
    if ((type == "specular" || type == "diffuse_specular") && o.contains("rs"))
      for (int c = 0; c < 3; ++c)
        rs = std::max(rs, std::abs(o.at("rs")[c].get<double>() - t.at("rs")[c].get<double>()));
    if (type == "isotropic" && o.contains("alpha"))
      alpha = std::max(alpha, std::abs(o.at("alpha").get<double>() / t.at("alpha").get<double>() - 1));
  }
  if (channels > 0) p->diffuse_rd_rms = std::sqrt(squares / channels);
  if (rs >= 0) p->mirror_rs_error = rs;
  if (alpha >= 0) p->ward_alpha_error = alpha;
}

Section RecoveryBudget(const BenchSettings& s, const Machine& machine, Steps& steps) {
  // --quick: room_diffuse at a budget nothing meets, a tight one and the
  // defaults; the full run: room_ladder (every rung) at 2 to 16 s as well.
  std::vector<std::pair<std::string, std::vector<std::string>>> runs = {
      {"room_diffuse", {"0.5", "3", "none"}}};
  if (!s.quick) runs.push_back({"room_ladder", {"2", "4", "6", "8", "16", "none"}});
  size_t total = 0, done = 0;
  for (const auto& r : runs) total += r.second.size();
  std::vector<BudgetPoint> points;
  for (const auto& [fixture, budgets] : runs) {
    const std::filesystem::path folder = s.fixtures / fixture;
    const nlohmann::json truth =
        ReadJsonFile((folder / "truth.json").string(), (folder / "truth.json").string()).at("materials");
    for (const std::string& budget : budgets) {
      steps.Step("recovery budget", done++, total);
      TempDir out;
      std::vector<std::string> args = {"recover", (folder / "bundle").string(), "--out",
                                       (out.path() / "r").string(), "--quiet"};
      if (budget != "none") args.insert(args.end(), {"--budget", budget});
      const ChildRun run = RunChild(std::filesystem::read_symlink("/proc/self/exe"), args, Environment(),
                                    out.path() / "recover.log", steps.Stage("recovery budget"));
      if (!run.ok) throw std::runtime_error("recovery budget: " + fixture + ": " + run.failure);
      const nlohmann::json m = ReadJsonFile((out.path() / "r/materials.json").string(), "materials.json");
      BudgetPoint p;
      p.fixture = fixture, p.budget = budget, p.seconds = run.seconds;
      p.plan = m.at("lumiere").at("budget");
      ScoreRungs(m.at("objects"), truth, &p);
      points.push_back(p);
    }
  }
  steps.Done();

  Table table;
  table.notes = {
      "whole `lumiere recover` processes (seconds: wall from the spawn to the exit; cpu_seconds: the child's "
      "user + system)",
      "budget none: recover's defaults; the plan's columns from materials.json lumiere.budget "
      "(docs/forward.md, \"Time budget\")",
      "diffuse_rd_rms: over the diffuse objects recovered diffuse; mirror_rs_error: the largest |rs - true| "
      "of the "
      "specular and diffuse_specular objects on their rung; ward_alpha_error: the largest |alpha / true - 1| "
      "of the "
      "isotropic ones; right_rungs: objects on their true rung of the observed ones (empty: none of that "
      "rung)"};
  table.notes.push_back(
      "glossy_samples: k of the ladder's plan (k^2 a triangle; core/ladder.h), empty where nothing climbed; "
      "ladder_skipped: the climbs and rounds it left out for time");
  table.columns = {"fixture",        "budget_s",        "seconds",         "cpu_seconds",
                   "element_size_m", "emitter_samples", "glossy_samples",  "ladder_skipped",
                   "fits",           "diffuse_rd_rms",  "mirror_rs_error", "ward_alpha_error",
                   "right_rungs",    "observed_objects"};
  auto cell = [](double v) { return std::isnan(v) ? std::string() : Fmt(v); };
  nlohmann::json rows = nlohmann::json::array();
  std::vector<std::string> lines;
  for (const BudgetPoint& p : points) {
    const bool planned = !p.plan.is_null(), climbed = planned && p.plan.contains("ladder");
    table.rows.push_back({p.fixture, p.budget, Fmt(p.seconds.wall), Fmt(p.seconds.cpu),
                          planned ? Fmt(p.plan.at("element_size_m").get<double>()) : "",
                          planned ? std::to_string(p.plan.at("emitter_samples").get<int>()) : "",
                          climbed ? std::to_string(p.plan.at("ladder").at("glossy_samples").get<int>()) : "",
                          climbed ? std::to_string(p.plan.at("ladder").at("skipped").size()) : "",
                          planned ? (p.plan.at("fits").get<bool>() ? "true" : "false") : "",
                          cell(p.diffuse_rd_rms), cell(p.mirror_rs_error), cell(p.ward_alpha_error),
                          std::to_string(p.right_rungs), std::to_string(p.ladder_objects)});
    rows.push_back({{"fixture", p.fixture},
                    {"budget", p.budget},
                    {"seconds", p.seconds.wall},
                    {"diffuse_rd_rms", std::isnan(p.diffuse_rd_rms) ? nlohmann::json(nullptr)
                                                                    : nlohmann::json(p.diffuse_rd_rms)},
                    {"right_rungs", p.right_rungs},
                    {"observed_objects", p.ladder_objects}});
    lines.push_back(p.fixture + " budget " + p.budget + ": " + Fmt(p.seconds.wall, "%.3g") + " s, rd RMS " +
                    cell(p.diffuse_rd_rms) + ", " + std::to_string(p.right_rungs) + "/" +
                    std::to_string(p.ladder_objects) + " on their rung");
  }
  Chart chart;
  chart.title = "Recovery: accuracy vs time for `recover --budget`, per rung";
  chart.x_label = "seconds (whole recover process)";
  chart.y_label = "error (rd RMS; rs abs; alpha relative)";
  chart.notes = {
      "each marker a budget (rightmost: the defaults); errors under 1e-4 drawn at 1e-4; recovery_budget.csv "
      "has the plans",
      machine.Line()};
  for (const auto& [fixture, budgets] : runs) {
    ChartSeries rd{fixture + " diffuse rd RMS", {}, {}, true, false};
    ChartSeries rs{fixture + " mirror rs error", {}, {}, true, false};
    ChartSeries alpha{fixture + " Ward alpha error", {}, {}, true, false};
    for (const BudgetPoint& p : points) {
      if (p.fixture != fixture) continue;
      const double t = p.seconds.wall;
      if (!std::isnan(p.diffuse_rd_rms)) rd.x.push_back(t), rd.y.push_back(p.diffuse_rd_rms);
      if (!std::isnan(p.mirror_rs_error))
        rs.x.push_back(t), rs.y.push_back(std::max(p.mirror_rs_error, 1e-4));
      if (!std::isnan(p.ward_alpha_error))
        alpha.x.push_back(t), alpha.y.push_back(std::max(p.ward_alpha_error, 1e-4));
    }
    for (ChartSeries* c : {&rd, &rs, &alpha})
      if (!c->x.empty()) chart.series.push_back(*c);
  }
  Section out;
  out.files = {{"recovery_budget.csv", table.Text(machine, s.quick)},
               {"recovery_budget.svg", LogLogSvg(chart)}};
  out.summary = rows;
  for (const std::string& l : lines) out.lines.push_back("budget        " + l);
  return out;
}

// Every item of issue 9's list is measured; the JSON keeps the key.
const std::vector<std::string> kNotImplemented = {};

}  // namespace

CommandRun AddBenchCommand(CLI::App& app, const std::function<bool()>& interrupted) {
  struct Options {
    bool quick = false;
    std::string out;
    std::string fixtures = std::string(LUMIERE_SOURCE_DIR) + "/fixtures";
    OutputFlags output;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand(
      "bench",
      "Speed against accuracy on this machine: CSV tables and log-log SVG charts (docs/benchmarks.md)");
  command->add_flag("--quick", options->quick, "Fewer settings and shorter timings (well under 2 minutes)");
  command->add_option("--out", options->out, "The folder to write the tables and charts into")->required();
  command
      ->add_option("--fixtures", options->fixtures,
                   "The fixtures folder (cornell, room_diffuse); default: the source tree's")
      ->capture_default_str();
  AddOutputFlags(
      command, &options->output,
      "Print the measurements (per section), the machine, what is not implemented, and \"written\"");
  return [options, interrupted] {
    const auto start = Clock::now();
    BenchSettings settings;
    settings.quick = options->quick;
    settings.fixtures = options->fixtures;
    settings.min_seconds = options->quick ? 0.05 : 0.3;
    const Machine machine = Machine::This();
    Steps steps(options->output.quiet, interrupted);
    const Cornell cornell(settings.fixtures);
    std::vector<Section> sections;
    sections.push_back(FormFactors(settings, machine, steps));
    sections.push_back(FormFactorRowsOnCornell(settings, machine, cornell, steps));
    sections.push_back(Radiosity(settings, machine, cornell, steps));
    sections.push_back(Scaling(settings, machine, cornell, steps));
    sections.push_back(Detection(settings, machine, steps));
    sections.push_back(ForwardVsCycles(settings, machine, cornell, steps));
    sections.push_back(RecoveryBudget(settings, machine, steps));
    steps.Done();
    // All measured: write each file atomically.
    const std::filesystem::path out(options->out);
    std::filesystem::create_directories(out);
    nlohmann::json written = nlohmann::json::array();
    for (const Section& section : sections)
      for (const auto& [name, contents] : section.files) {
        WriteFileAtomic(out / name, contents);
        written.push_back((out / name).string());
      }
    const double seconds = SecondsSince(start);
    if (options->output.json) {
      nlohmann::json doc = {{"quick", options->quick},
                            {"machine",
                             {{"cores", machine.cores},
                              {"cpu", machine.cpu},
                              {"date", machine.date},
                              {"load_average", machine.load}}},
                            {"form_factors", sections[0].summary},
                            {"form_factor_rows", sections[1].summary},
                            {"radiosity", sections[2].summary},
                            {"scaling", sections[3].summary},
                            {"detection", sections[4].summary},
                            {"forward_vs_cycles", sections[5].summary},
                            {"recovery_budget", sections[6].summary},
                            {"not_implemented", kNotImplemented},
                            {"seconds", seconds},
                            {"written", written}};
      PrintJson(doc);
      return 0;
    }
    if (options->output.quiet) return 0;
    std::cout << "bench" << (options->quick ? " --quick" : "") << " on " << machine.Line() << "\n";
    for (const Section& section : sections)
      for (const std::string& line : section.lines) std::cout << "  " << line << "\n";
    for (const std::string& line : kNotImplemented) std::cout << "  " << line << "\n";
    std::cout << "wrote " << written.size() << " files into " << options->out << " in "
              << Fmt(seconds, "%.1f") << " s\n";
    return 0;
  };
}

}  // namespace lumiere
