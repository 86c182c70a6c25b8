#include "bench/suite/common.h"

namespace lumiere {
namespace {

// ---------------------------------------------------------------- item 3
// Forward rendering against Blender Cycles on the Cornell view (the forward
// accuracy and speed goals): each lumiere setting's whole render (form factors or the
// hierarchy, the view's pixel geometry, the solve, the image) timed in this
// process, the defaults also as whole `lumiere render` processes, and Cycles
// at several sample counts (fixtures/blender/bench_cycles.py: the fixture's
// own scene description, its render call timed inside Blender), every image
// scored against the fixture's 2048-spp frame by one metric
// (bench/forward_error.h, as tests/forward_vs_cycles_test.cpp).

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
  const nlohmann::json registration = {{"camera", IntrinsicsJson(camera)},
                                       {"cam_from_world", PoseJson(*cornell.bundle.KnownPose())}};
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
  const ChildRun run = RunChild(LumiereExecutable(), args, Environment(), folder.path() / "render.log",
                                steps.Stage("forward vs Cycles"));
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

// The defaults of both solvers as whole processes, and the speed goal's
// setting (docs/forward.md, "The speed goal": 6 cm elements, one ray for
// far pairs under 0.003, 2 x 2 points for the emitters' pairs, the
// differential form factor beyond 8 element sizes).
// Failures go to *failures, one line each.
std::vector<ForwardPoint> ProcessPoints(const Cornell& cornell, const Camera& camera,
                                        const CountedPixels& counted, const Image& reference,
                                        const std::filesystem::path& bundle, size_t first_step, Steps& steps,
                                        std::vector<std::string>* failures) {
  std::vector<ForwardPoint> points;
  for (const char* method : {"raycast", "hierarchical", "speed"}) {
    steps.Step("forward vs Cycles", first_step + (method[0] == 'h') + 2 * (method[0] == 's'), first_step + 3);
    LumiereSetting setting;
    setting.method = method[0] == 'h' ? "hierarchical" : "raycast";
    setting.setting = method[0] == 'r'   ? "ray cast extent/16"
                      : method[0] == 'h' ? "hierarchical epsilon " + Fmt(setting.epsilon, "%g")
                                         : "ray cast 0.06 m (the speed setting of docs/forward.md)";
    if (method[0] == 's') setting.value = 0.06;
    if (method[0] == 's')
      setting.render_args = {"--element-size",         "0.06", "--single-ray-below", "0.003",
                             "--emitter-pair-samples", "2",    "--far-factor",       "8"};
    std::string failure;
    if (auto p = RenderProcess(cornell, camera, setting, bundle, counted, reference, steps, &failure))
      points.push_back(*p);
    else
      failures->push_back(std::string(method) + ": " + failure);
  }
  return points;
}

// The table's notes: the view, the reference, how each renderer is timed.
std::vector<std::string> ForwardNotes(const Camera& camera, int reduce, size_t counted_pixels,
                                      const Machine& machine, bool quick, const CyclesRuns& cycles) {
  return {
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
          (quick ? std::string("; --quick: the hemicubes at D = 8") : std::string()) +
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
}

// Error vs time, one series per renderer and setting.
Chart ForwardChart(const std::vector<ForwardPoint>& points, const ForwardPoint* default_point,
                   const Camera& camera, const CyclesRuns& cycles, const std::vector<int>& samples,
                   double target, const Machine& machine) {
  Chart chart;
  chart.title = "Forward rendering vs Blender Cycles: error vs time (Cornell view, " +
                std::to_string(camera.width) + "x" + std::to_string(camera.height) + ")";
  chart.x_label = "seconds (lumiere: the whole render; Cycles: its render call, without Blender's start-up)";
  chart.y_label = "relative mean absolute radiance error";
  chart.notes = {"against the fixture's 2048-spp Cycles frame; the forward accuracy goal: " +
                     Fmt(100 * target, "%g") + "%; " +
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

  return chart;
}

// The summary's lines: lumiere's default and whole-process points, Cycles' points.
std::vector<std::string> SummaryLines(const std::vector<ForwardPoint>& points,
                                      const ForwardPoint* default_point, const CyclesRuns& cycles,
                                      const Camera& camera) {
  std::vector<std::string> out;
  std::string line = "forward       Cornell " + std::to_string(camera.width) + "x" +
                     std::to_string(camera.height) + " vs its 2048-spp frame: ";
  if (default_point)
    line += "lumiere default " + Fmt(100 * default_point->error, "%.3g") + "% in " +
            Fmt(default_point->seconds.wall, "%.3g") + " s";
  for (const ForwardPoint& p : points)
    if (p.series == "render_process" && p.value == LumiereSetting{}.divisions)
      line += " (whole process " + Fmt(p.seconds.wall, "%.3g") + " s)";
  out.push_back(line);
  std::string cycles_line = "              Cycles: ";
  if (!cycles.skipped.empty()) cycles_line += "skipped, " + cycles.skipped;
  for (size_t k = 0; k < cycles.points.size(); ++k)
    cycles_line += (k ? ", " : "") + Fmt(cycles.points[k].value, "%g") + " spp " +
                   Fmt(100 * cycles.points[k].error, "%.3g") + "% in " +
                   Fmt(cycles.points[k].seconds.wall, "%.3g") + " s";
  out.push_back(cycles_line);
  return out;
}

// Each renderer's time to reach the target, and their ratio.
std::string Headline(const ForwardPoint* fastest, const CyclesRuns& cycles, const TimeToTarget& cycles_time,
                     double ratio, double cpu_ratio, double target) {
  std::string headline = "time to reach " + Fmt(100 * target, "%g") + "%: lumiere ";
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
  return headline;
}

}  // namespace

Section ForwardVsCycles(const BenchSettings& s, const Machine& machine, const Cornell& cornell,
                        Steps& steps) {
  constexpr double kTarget = 0.03;  // the forward accuracy goal on the Cornell view
  // --quick: half the resolution (4x fewer pixels and rays, for Cycles too)
  // against the reference averaged over 2 x 2 pixels, which is what the
  // reference's box filter gives at that size.
  const int reduce = s.quick ? 2 : 1;
  const Camera camera = ScaledCamera(cornell.bundle.camera->camera, 1.0 / reduce);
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
  std::vector<std::string> process_failures;
  const std::vector<ForwardPoint> processes =
      ProcessPoints(cornell, camera, counted, reference, s.fixtures / "cornell/bundle", settings.size(),
                    steps, &process_failures);
  points.insert(points.end(), processes.begin(), processes.end());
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
  table.notes = ForwardNotes(camera, reduce, counted_pixels, machine, s.quick, cycles);
  for (const std::string& f : process_failures) table.notes.push_back("render_process failed: " + f);
  const std::string headline = Headline(fastest, cycles, cycles_time, ratio, cpu_ratio, kTarget);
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

  const ForwardPoint* default_point = nullptr;
  for (const ForwardPoint& p : points)
    if (p.is_default) default_point = &p;
  const Chart chart = ForwardChart(points, default_point, camera, cycles, samples, kTarget, machine);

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
  out.lines = SummaryLines(points, default_point, cycles, camera);
  out.lines.push_back("              " + headline);
  return out;
}

}  // namespace lumiere
