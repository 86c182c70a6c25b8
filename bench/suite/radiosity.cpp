#include "bench/suite/common.h"

namespace lumiere {
namespace {

// Item 2's hierarchical epsilon: hierarchical radiosity (core/render/hierarchical.h)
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

}  // namespace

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

}  // namespace lumiere
