#include <fstream>
#include <random>
#include <sstream>

#include "bench/suite/common.h"

namespace lumiere {
namespace {

// ---------------------------------------------------------------- tessellation
// `lumiere recover` on one photo with its model cut into more triangles, the
// geometry unchanged (a planar cut), or with the cuts' inner vertices moved
// off their plane by up to 0.5 mm (a scan's noise, which no merge of coplanar
// faces undoes): time, peak memory and how far each recovered rd moves from
// the model as written.

// The scene as OBJ text with each polygon cut: a convex planar quadrilateral
// into a grid of cells of at most `step` metres (two triangles each), any
// other polygon's triangles each into n^2 of at most `step`. Inner vertices
// of each polygon move along its front by up to `jitter` metres.
std::string Retessellated(const Scene& scene, double step, double jitter, unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> offset(-jitter, jitter);
  std::ostringstream obj;
  obj.precision(9);
  obj << "# lumiere bench: cut at " << step << " m, jitter " << jitter << " m\nmtllib scene.mtl\n";
  int vertices = 0;
  for (const Object& object : scene.objects) {
    obj << "o " << object.name << "\n";
    for (size_t pi = 0; pi < object.polygons.size(); ++pi) {
      const Polygon& p = object.polygons[pi];
      if (const Material* m = scene.MaterialOf(p)) obj << "usemtl " << m->name << "\n";
      // One patch: corners a, b, c (a triangle) or a, b, c, d (a quad) cut
      // into nu x nv; inner vertices jittered.
      auto patch = [&](const std::vector<Eigen::Vector3d>& c, int nu, int nv) {
        const int first = vertices + 1;
        const bool quad = c.size() == 4;
        for (int j = 0; j <= nv; ++j)
          for (int i = 0; i <= nu; ++i) {
            const double s = double(i) / nu, t = double(j) / nv;
            Eigen::Vector3d x = quad ? Eigen::Vector3d((1 - s) * (1 - t) * c[0] + s * (1 - t) * c[1] +
                                                       s * t * c[2] + (1 - s) * t * c[3])
                                     : Eigen::Vector3d(c[0] + s * (c[1] - c[0]) + t * (c[2] - c[0]));
            const bool inner = i > 0 && j > 0 && i < nu && j < nv && (quad || i + j < nu);
            if (inner && jitter > 0) x += offset(random) * p.front;
            obj << "v " << x.x() << " " << x.y() << " " << x.z() << "\n";
            ++vertices;
          }
        auto id = [&](int i, int j) { return first + j * (nu + 1) + i; };
        for (int j = 0; j < nv; ++j)
          for (int i = 0; i < nu; ++i) {
            if (!quad && i + j >= nu) continue;
            obj << "f " << id(i, j) << " " << id(i + 1, j) << " " << id(i + 1, j + 1) << "\n";
            if (quad || i + j + 1 < nu) {
              if (quad)
                obj << "f " << id(i, j) << " " << id(i + 1, j + 1) << " " << id(i, j + 1) << "\n";
              else
                obj << "f " << id(i + 1, j) << " " << id(i + 1, j + 1) << " " << id(i, j + 1) << "\n";
            }
          }
      };
      std::vector<Eigen::Vector3d> loop;
      for (int i : p.position) loop.push_back(scene.positions[i]);
      if (loop.size() == 4 && p.planar && IsConvexLoop(loop)) {
        const int nu = std::max(1, int(std::ceil((loop[1] - loop[0]).norm() / step)));
        const int nv = std::max(1, int(std::ceil((loop[3] - loop[0]).norm() / step)));
        patch(loop, nu, nv);
        continue;
      }
      for (const Triangle& t : object.triangles) {
        if (t.polygon != int(pi)) continue;
        const std::vector<Eigen::Vector3d> c = {scene.positions[t.v[0]], scene.positions[t.v[1]],
                                                scene.positions[t.v[2]]};
        const double longest = std::max({(c[1] - c[0]).norm(), (c[2] - c[1]).norm(), (c[0] - c[2]).norm()});
        const int n = std::max(1, int(std::ceil(longest / step)));
        patch(c, n, n);
      }
    }
  }
  return obj.str();
}

struct CutPoint {
  std::string cut;  // "as written", "planar", "jitter 0.5 mm"
  double step = 0;
  size_t triangles = 0;
  bool ok = false;
  std::string failure;
  Timing seconds;
  double peak_mib = 0;
  double rd_shift = std::numeric_limits<double>::quiet_NaN();  // largest |rd - rd as written|, any channel
  int models_changed = 0;
};

}  // namespace

Section Tessellation(const BenchSettings& s, const Machine& machine, Steps& steps) {
  const std::string fixture = "room_diffuse";
  const std::filesystem::path bundle = s.fixtures / fixture / "bundle";
  const Bundle original = LoadBundle(bundle);
  const double extent = original.scene.Bounds().sizes().maxCoeff();
  // Steps of extent / N: N 6, 12 (--quick), 30, 100, 320 (about 340, 1.3k, 8k, 95k and 1M
  // triangles on room_diffuse), planar and jittered (the jittered cuts in the full run only).
  std::vector<std::pair<std::string, double>> cuts = {
      {"as written", 0}, {"planar", extent / 6}, {"planar", extent / 12}};
  if (!s.quick) {
    for (double n : {30, 100, 320}) cuts.push_back({"planar", extent / n});
    for (double n : {6, 12, 30, 100, 320}) cuts.push_back({"jitter 0.5 mm", extent / n});
  }
  std::vector<CutPoint> points;
  nlohmann::json reference;
  for (size_t k = 0; k < cuts.size(); ++k) {
    steps.Step("tessellation", k, cuts.size());
    TempDir dir;
    CutPoint p;
    p.cut = cuts[k].first, p.step = cuts[k].second;
    std::filesystem::path input = bundle;
    if (p.step > 0) {
      input = dir.path() / "bundle";
      std::filesystem::copy(bundle, input, std::filesystem::copy_options::recursive);
      const std::string obj = Retessellated(original.scene, p.step, p.cut == "planar" ? 0 : 5e-4, 7);
      WriteFileAtomic(input / "scene.obj", obj);
    }
    {
      std::ifstream in(input / "scene.obj");
      std::string line;
      while (std::getline(in, line)) p.triangles += line.rfind("f ", 0) == 0;
    }
    if (p.step == 0) p.triangles = original.scene.TriangleCount();
    const ChildRun run = RunChild(
        LumiereExecutable(), {"recover", input.string(), "--out", (dir.path() / "r").string(), "--quiet"},
        Environment(), dir.path() / "recover.log", steps.Stage("tessellation"));
    p.ok = run.ok, p.failure = run.failure, p.seconds = run.seconds, p.peak_mib = run.peak_mib;
    if (run.ok) {
      const nlohmann::json objects =
          ReadJsonFile((dir.path() / "r/materials.json").string(), "materials.json").at("objects");
      if (p.step == 0) reference = objects;
      p.rd_shift = 0;
      for (const auto& [name, o] : objects.items()) {
        if (!reference.contains(name)) continue;
        const nlohmann::json& r = reference.at(name);
        p.models_changed += o.at("model") != r.at("model");
        if (o.contains("rd") && r.contains("rd"))
          for (int c = 0; c < 3; ++c)
            p.rd_shift = std::max(p.rd_shift, std::abs(o["rd"][c].get<double>() - r["rd"][c].get<double>()));
      }
    }
    points.push_back(p);
  }
  steps.Done();

  Table table;
  table.notes = {
      "`lumiere recover` of " + fixture +
          " (the same photo) with scene.obj cut into triangles of at "
          "most step_m (planar: the same geometry; jitter: inner vertices up to 0.5 mm off their plane)",
      "seconds: the whole process; peak_mib: its largest resident set (wait4's ru_maxrss); rd_shift: "
      "the largest |rd - rd of the model as written| over objects and channels; models_changed: "
      "objects whose model differs from the model as written's"};
  table.columns = {"cut",      "step_m",   "triangles",      "seconds", "cpu_seconds",
                   "peak_mib", "rd_shift", "models_changed", "failure"};
  nlohmann::json rows = nlohmann::json::array();
  std::vector<std::string> lines;
  Chart chart;
  chart.title = "Recover's time against the model's triangles (" + fixture + ", one photo)";
  chart.x_label = "triangles in scene.obj";
  chart.y_label = "seconds (whole recover process)";
  chart.notes = {
      "planar: cuts that keep the geometry (merged back into the written polygons); jitter 0.5 mm: "
      "merged back as near-planar (within 1 mm of the outline's plane)",
      machine.Line()};
  ChartSeries planar{"planar cut", {}, {}, true, true}, jittered{"jitter 0.5 mm", {}, {}, true, true};
  ChartSeries planar_mib{"planar cut", {}, {}, true, true}, jittered_mib{"jitter 0.5 mm", {}, {}, true, true};
  for (const CutPoint& p : points) {
    const std::string shift = std::isnan(p.rd_shift) ? std::string() : Fmt(p.rd_shift, "%.2e");
    table.rows.push_back({p.cut, p.step > 0 ? Fmt(p.step, "%.4f") : "", std::to_string(p.triangles),
                          Fmt(p.seconds.wall), Fmt(p.seconds.cpu), Fmt(p.peak_mib, "%.0f"), shift,
                          std::to_string(p.models_changed), p.failure});
    rows.push_back(
        {{"cut", p.cut},
         {"triangles", p.triangles},
         {"seconds", p.seconds.wall},
         {"peak_mib", p.peak_mib},
         {"ok", p.ok},
         {"rd_shift", std::isnan(p.rd_shift) ? nlohmann::json(nullptr) : nlohmann::json(p.rd_shift)},
         {"models_changed", p.models_changed}});
    const bool jitter = p.cut == "jitter 0.5 mm";
    (jitter ? jittered : planar).x.push_back(double(p.triangles));
    (jitter ? jittered : planar).y.push_back(p.seconds.wall);
    (jitter ? jittered_mib : planar_mib).x.push_back(double(p.triangles));
    (jitter ? jittered_mib : planar_mib).y.push_back(p.peak_mib);
    lines.push_back(p.cut + (p.step > 0 ? " at " + Fmt(p.step, "%.3g") + " m" : "") + ": " +
                    std::to_string(p.triangles) + " triangles, " + Fmt(p.seconds.wall, "%.3g") + " s, " +
                    Fmt(p.peak_mib, "%.0f") + " MiB" + (p.ok ? ", rd shift " + shift : ", " + p.failure));
  }
  chart.series.push_back(planar);
  if (!jittered.x.empty()) chart.series.push_back(jittered);
  Chart memory = chart;
  memory.title = "Recover's peak memory against the model's triangles (" + fixture + ", one photo)";
  memory.y_label = "MiB (largest resident set)";
  memory.series = {planar_mib};
  if (!jittered_mib.x.empty()) memory.series.push_back(jittered_mib);
  Section out;
  out.files = {{"tessellation.csv", table.Text(machine, s.quick)},
               {"tessellation.svg", LogLogSvg(chart)},
               {"tessellation_memory.svg", LogLogSvg(memory)}};
  out.summary = rows;
  for (const std::string& l : lines) out.lines.push_back("tessellation  " + l);
  return out;
}

}  // namespace lumiere
