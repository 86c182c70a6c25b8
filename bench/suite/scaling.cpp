#include "bench/suite/common.h"

namespace lumiere {
namespace {

// One of the two series pairs: its table, its chart, the two series and
// their fitted log-log slopes.
struct ScalingSeries {
  Table table;
  Chart chart;
  ChartSeries first, second;
  double first_slope = 0, second_slope = 0;
};

// Time vs elements: the form-factor matrix (ray cast) and one Gauss-Seidel solve.
ScalingSeries ElementScaling(const BenchSettings& s, const Machine& machine, const Cornell& cornell,
                             const RayCaster& occluders, const std::vector<int>& divisions,
                             size_t total_steps, Steps& steps) {
  const Scene& scene = cornell.bundle.scene;
  ScalingSeries out;
  Table& elements = out.table;
  elements.notes = {"Cornell box at element sizes of extent / D (extent " + Fmt(cornell.extent, "%.3f") +
                        " m; recover's default D = 16): ray-cast form factors (RadiositySystem, TBB over " +
                        std::to_string(machine.cores) + " cores) and one Gauss-Seidel solve",
                    "slope: least squares of log10 seconds on log10 elements over the rows of the series"};
  elements.columns = {"series", "divisions", "element_size_m", "elements", "seconds", "slope"};
  ChartSeries& form_factors = out.first;
  form_factors = {"form factors (ray cast)", {}, {}, true, true};
  ChartSeries& solve = out.second;
  solve = {"Gauss-Seidel solve", {}, {}, true, true};
  std::vector<double> element_size;
  for (size_t k = 0; k < divisions.size(); ++k) {
    steps.Step("scaling", k, total_steps);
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
  const double ff_slope = out.first_slope = FitPowerLaw(form_factors.x, form_factors.y).slope;
  const double solve_slope = out.second_slope = FitPowerLaw(solve.x, solve.y).slope;
  for (const auto& [series, slope, name] :
       {std::tuple{&form_factors, ff_slope, "form_factors"}, std::tuple{&solve, solve_slope, "solve"}})
    for (size_t k = 0; k < divisions.size(); ++k)
      elements.rows.push_back({name, std::to_string(divisions[k]), Fmt(element_size[k], "%.4f"),
                               Fmt(series->x[k], "%.0f"), Fmt(series->y[k], "%.4e"), Fmt(slope, "%.3f")});
  elements.notes.push_back("fitted slopes: form_factors " + Fmt(ff_slope, "%.3f") + ", solve " +
                           Fmt(solve_slope, "%.3f"));
  Chart& element_chart = out.chart;
  element_chart.title = "Scaling: time vs elements (Cornell box)";
  element_chart.x_label = "elements";
  element_chart.y_label = "seconds";
  element_chart.notes = {"dashed: the fitted power law", machine.Line()};
  element_chart.series = {form_factors, solve};

  return out;
}

// Time vs pixels: the view's pixel geometry (each pixel's primary hit,
// element, and the emitter form factors with 4^2 shadow rays: what render
// and recover build per view) and the re-render from it (per-pixel
// arithmetic, the inverse's inner loop) at several resolutions.
ScalingSeries PixelScaling(const BenchSettings& s, const Machine& machine, const Cornell& cornell,
                           const RayCaster& occluders, size_t first_step, size_t total_steps, Steps& steps) {
  const Scene& scene = cornell.bundle.scene;
  const TagSet* tags = cornell.bundle.tags ? &*cornell.bundle.tags : nullptr;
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
  ScalingSeries out;
  Table& pixels = out.table;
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
  ChartSeries& geometry = out.first;
  geometry = {"pixel geometry (rays)", {}, {}, true, true};
  ChartSeries& rerender = out.second;
  rerender = {"re-render (arithmetic)", {}, {}, true, true};
  std::vector<std::pair<int, int>> sizes;
  for (size_t k = 0; k < scales.size(); ++k) {
    steps.Step("scaling", first_step + k, total_steps);
    const Camera camera = ScaledCamera(cornell.bundle.camera->camera, scales[k]);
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
  const double geometry_slope = out.first_slope = FitPowerLaw(geometry.x, geometry.y).slope;
  const double render_slope = out.second_slope = FitPowerLaw(rerender.x, rerender.y).slope;
  for (const auto& [series, slope, name] : {std::tuple{&geometry, geometry_slope, "pixel_geometry"},
                                            std::tuple{&rerender, render_slope, "rerender"}})
    for (size_t k = 0; k < scales.size(); ++k)
      pixels.rows.push_back({name, std::to_string(sizes[k].first), std::to_string(sizes[k].second),
                             Fmt(series->x[k], "%.0f"), Fmt(series->y[k], "%.4e"), Fmt(slope, "%.3f")});
  pixels.notes.push_back("fitted slopes: pixel_geometry " + Fmt(geometry_slope, "%.3f") + ", rerender " +
                         Fmt(render_slope, "%.3f"));
  Chart& pixel_chart = out.chart;
  pixel_chart.title = "Scaling: time vs pixels (Cornell box's view)";
  pixel_chart.x_label = "pixels";
  pixel_chart.y_label = "seconds";
  pixel_chart.notes = {"dashed: the fitted power law; " + std::to_string(system.size()) + " elements",
                       machine.Line()};
  pixel_chart.series = {geometry, rerender};

  return out;
}

}  // namespace

Section Scaling(const BenchSettings& s, const Machine& machine, const Cornell& cornell, Steps& steps) {
  const RayCaster occluders(cornell.bundle.scene);
  const std::vector<int> divisions =
      s.quick ? std::vector<int>{4, 6, 8, 12} : std::vector<int>{4, 6, 8, 12, 16, 24};
  const size_t total_steps = divisions.size() + 4;
  const ScalingSeries e = ElementScaling(s, machine, cornell, occluders, divisions, total_steps, steps);
  const ScalingSeries p = PixelScaling(s, machine, cornell, occluders, divisions.size(), total_steps, steps);
  const ChartSeries &form_factors = e.first, &solve = e.second, &geometry = p.first, &rerender = p.second;
  const double ff_slope = e.first_slope, solve_slope = e.second_slope;
  const double geometry_slope = p.first_slope, render_slope = p.second_slope;
  Section out;
  out.files = {{"scaling_elements.csv", e.table.Text(machine, s.quick)},
               {"scaling_elements.svg", LogLogSvg(e.chart)},
               {"scaling_pixels.csv", p.table.Text(machine, s.quick)},
               {"scaling_pixels.svg", LogLogSvg(p.chart)}};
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

}  // namespace lumiere
