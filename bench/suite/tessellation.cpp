#include <fstream>
#include <map>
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

// The scene as OBJ text with each object that lies on a sphere (50 polygons
// or more, every corner within 1% of the radius from its corners' mean) cut finer: each triangle
// into m^2, every new corner moved onto the sphere, with its normal as `vn`
// (a finer model of the same ball); the other objects' polygons as written.
std::string Rounder(const Scene& scene, int m) {
  std::ostringstream obj;
  obj.precision(9);
  obj << "# lumiere bench: spheres cut " << m << " x " << m << "\nmtllib scene.mtl\n";
  int vertices = 0, normals = 0;
  for (const Object& object : scene.objects) {
    obj << "o " << object.name << "\n";
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    int corners = 0;
    for (const Triangle& t : object.triangles)
      for (int i : t.v) centre += scene.positions[i], ++corners;
    centre /= std::max(corners, 1);
    double radius = 0, worst = 0;
    for (const Triangle& t : object.triangles)
      for (int i : t.v) radius += (scene.positions[i] - centre).norm() / corners;
    for (const Triangle& t : object.triangles)
      for (int i : t.v) worst = std::max(worst, std::abs((scene.positions[i] - centre).norm() - radius));
    // (A box's or a rectangle's corners lie on a sphere too: a ball has many.)
    const bool sphere = object.polygons.size() >= 50 && worst < 0.01 * radius;
    int material = -2;
    for (size_t pi = 0; pi < object.polygons.size(); ++pi) {
      const Polygon& p = object.polygons[pi];
      if (p.material != material) {
        material = p.material;
        if (const Material* mat = scene.MaterialOf(p)) obj << "usemtl " << mat->name << "\n";
      }
      if (!sphere) {
        for (int i : p.position) {
          const Eigen::Vector3d& x = scene.positions[i];
          obj << "v " << x.x() << " " << x.y() << " " << x.z() << "\n";
        }
        obj << "f";
        for (size_t k = 0; k < p.position.size(); ++k) obj << " " << vertices + 1 + int(k);
        obj << "\n";
        vertices += int(p.position.size());
        continue;
      }
      for (const Triangle& t : object.triangles) {
        if (t.polygon != int(pi)) continue;
        const Eigen::Vector3d a = scene.positions[t.v[0]], b = scene.positions[t.v[1]],
                              c = scene.positions[t.v[2]];
        const int first = vertices + 1, first_normal = normals + 1;
        for (int j = 0; j <= m; ++j)
          for (int i = 0; i + j <= m; ++i) {
            const Eigen::Vector3d x = a + (double(i) / m) * (b - a) + (double(j) / m) * (c - a);
            const Eigen::Vector3d n = (x - centre).normalized();
            const Eigen::Vector3d on = centre + radius * n;
            obj << "v " << on.x() << " " << on.y() << " " << on.z() << "\nvn " << n.x() << " " << n.y() << " "
                << n.z() << "\n";
            ++vertices, ++normals;
          }
        // Row j holds m + 1 - j corners.
        auto id = [&](int i, int j) { return j * (m + 1) - j * (j - 1) / 2 + i; };
        auto corner = [&](int i, int j) {
          return " " + std::to_string(first + id(i, j)) + "//" + std::to_string(first_normal + id(i, j));
        };
        for (int j = 0; j < m; ++j)
          for (int i = 0; i + j < m; ++i) {
            obj << "f" << corner(i, j) << corner(i + 1, j) << corner(i, j + 1) << "\n";
            if (i + j + 1 < m)
              obj << "f" << corner(i + 1, j) << corner(i + 1, j + 1) << corner(i, j + 1) << "\n";
          }
      }
    }
  }
  return obj.str();
}

struct CutPoint {
  std::string fixture;
  std::string cut;  // "as written", "planar", "jitter 0.5 mm", "curved"
  double step = 0;  // planar and jitter: metres; curved: m (each sphere triangle into m^2)
  size_t triangles = 0;
  bool ok = false;
  std::string failure;
  Timing seconds;
  double peak_mib = 0;
  double rd_shift = std::numeric_limits<double>::quiet_NaN();  // largest |rd - rd as written|, any channel
  int models_changed = 0;
  int reliable_changed = 0;  // of those, objects reliable as written
};

// One whole `lumiere recover` of cut p (its fixture's scene `written`):
// its time, memory and how far its rd moved from the as-written run's
// (references, kept per fixture; the as-written run comes first).
void RunCut(const BenchSettings& s, const Bundle& written, std::map<std::string, nlohmann::json>* references,
            Steps& steps, CutPoint* out) {
  CutPoint& p = *out;
  TempDir dir;
  const std::filesystem::path bundle = s.fixtures / p.fixture / "bundle";
  std::filesystem::path input = bundle;
  if (p.step > 0) {
    input = dir.path() / "bundle";
    std::filesystem::copy(bundle, input, std::filesystem::copy_options::recursive);
    const std::string obj = p.cut == "curved"
                                ? Rounder(written.scene, int(p.step))
                                : Retessellated(written.scene, p.step, p.cut == "planar" ? 0 : 5e-4, 7);
    WriteFileAtomic(input / "scene.obj", obj);
  }
  {
    std::ifstream in(input / "scene.obj");
    std::string line;
    while (std::getline(in, line)) p.triangles += line.rfind("f ", 0) == 0;
  }
  if (p.step == 0) p.triangles = written.scene.TriangleCount();
  const ChildRun run = RunChild(LumiereExecutable(),
                                {"recover", input.string(), "--out", (dir.path() / "r").string(), "--quiet"},
                                Environment(), dir.path() / "recover.log", steps.Stage("tessellation"));
  p.ok = run.ok, p.failure = run.failure, p.seconds = run.seconds, p.peak_mib = run.peak_mib;
  if (!run.ok) return;
  const nlohmann::json objects =
      ReadJsonFile((dir.path() / "r/materials.json").string(), "materials.json").at("objects");
  if (p.step == 0) (*references)[p.fixture] = objects;
  const nlohmann::json& reference = (*references)[p.fixture];
  p.rd_shift = 0;
  for (const auto& [name, o] : objects.items()) {
    if (!reference.contains(name)) continue;
    const nlohmann::json& r = reference.at(name);
    const bool changed = o.at("model") != r.at("model");
    p.models_changed += changed;
    p.reliable_changed += changed && r.value("reliable", true);
    if (o.contains("rd") && r.contains("rd"))
      for (int c = 0; c < 3; ++c)
        p.rd_shift = std::max(p.rd_shift, std::abs(o["rd"][c].get<double>() - r["rd"][c].get<double>()));
  }
}

}  // namespace

Section Tessellation(const BenchSettings& s, const Machine& machine, Steps& steps) {
  const std::string fixture = "room_diffuse", curved = "room_curved";
  const Bundle original = LoadBundle(s.fixtures / fixture / "bundle");
  const Bundle round = LoadBundle(s.fixtures / curved / "bundle");
  const double extent = original.scene.Bounds().sizes().maxCoeff();
  // room_diffuse at steps of extent / N: N 6, 12 (--quick), 30, 100, 320 (about 340, 1.3k, 8k,
  // 95k and 1M triangles), planar and jittered (the jittered cuts in the full run only);
  // room_curved with its ball's 2208 triangles each cut into m^2, m 2 (--quick), 7 and 21
  // (about 9k, 110k and 1M triangles).
  std::vector<std::tuple<std::string, std::string, double>> cuts = {
      {fixture, "as written", 0}, {fixture, "planar", extent / 6}, {fixture, "planar", extent / 12}};
  if (!s.quick) {
    for (double n : {30, 100, 320}) cuts.push_back({fixture, "planar", extent / n});
    for (double n : {6, 12, 30, 100, 320}) cuts.push_back({fixture, "jitter 0.5 mm", extent / n});
  }
  cuts.push_back({curved, "as written", 0});
  for (int m : {2, 7, 21})
    if (m == 2 || !s.quick) cuts.push_back({curved, "curved", m});
  std::vector<CutPoint> points;
  std::map<std::string, nlohmann::json> references;
  for (size_t k = 0; k < cuts.size(); ++k) {
    steps.Step("tessellation", k, cuts.size());
    CutPoint p;
    std::tie(p.fixture, p.cut, p.step) = cuts[k];
    RunCut(s, p.fixture == fixture ? original : round, &references, steps, &p);
    points.push_back(p);
  }
  steps.Done();

  Table table;
  table.notes = {
      "`lumiere recover` of " + fixture +
          " (the same photo) with scene.obj cut into triangles of at "
          "most step (metres; planar: the same geometry; jitter: inner vertices up to 0.5 mm off their "
          "plane), and of " +
          curved + " with its ball's triangles each cut into step^2, the new corners on the sphere (curved)",
      "seconds: the whole process; peak_mib: its largest resident set (wait4's ru_maxrss); rd_shift: "
      "the largest |rd - rd of the model as written| over objects and channels; models_changed: "
      "objects whose model differs from the model as written's"};
  table.columns = {"fixture",  "cut",      "step",           "triangles",        "seconds", "cpu_seconds",
                   "peak_mib", "rd_shift", "models_changed", "reliable_changed", "failure"};
  nlohmann::json rows = nlohmann::json::array();
  std::vector<std::string> lines;
  Chart chart;
  chart.title = "Recover's time against the model's triangles (one photo each)";
  chart.x_label = "triangles in scene.obj";
  chart.y_label = "seconds (whole recover process)";
  chart.notes = {
      "planar: " + fixture + " cut, the geometry kept (merged back); jitter 0.5 mm: merged back near-planar",
      "curved: " + curved + "'s ball cut finer onto its sphere (its faces clustered)", machine.Line()};
  // Each series: the as-written run of its fixture, then its cuts.
  std::map<std::string, ChartSeries> time_of, memory_of;
  const std::vector<std::string> kinds = {"planar", "jitter 0.5 mm", "curved"};
  for (const std::string& kind : kinds) {
    time_of[kind] = memory_of[kind] = ChartSeries{kind == "planar" ? "planar cut" : kind, {}, {}, true, true};
  }
  for (const CutPoint& p : points) {
    const std::string shift = std::isnan(p.rd_shift) ? std::string() : Fmt(p.rd_shift, "%.2e");
    table.rows.push_back({p.fixture, p.cut, p.step > 0 ? Fmt(p.step, "%.4g") : "",
                          std::to_string(p.triangles), Fmt(p.seconds.wall), Fmt(p.seconds.cpu),
                          Fmt(p.peak_mib, "%.0f"), shift, std::to_string(p.models_changed),
                          std::to_string(p.reliable_changed), p.failure});
    rows.push_back(
        {{"fixture", p.fixture},
         {"cut", p.cut},
         {"triangles", p.triangles},
         {"seconds", p.seconds.wall},
         {"peak_mib", p.peak_mib},
         {"ok", p.ok},
         {"rd_shift", std::isnan(p.rd_shift) ? nlohmann::json(nullptr) : nlohmann::json(p.rd_shift)},
         {"models_changed", p.models_changed},
         {"reliable_changed", p.reliable_changed}});
    for (const std::string& kind : kinds) {
      // The as-written run starts each series of its fixture.
      const bool mine =
          p.cut == kind || (p.cut == "as written" && (p.fixture == curved) == (kind == "curved"));
      if (!mine || !p.ok) continue;
      time_of[kind].x.push_back(double(p.triangles));
      time_of[kind].y.push_back(p.seconds.wall);
      memory_of[kind].x.push_back(double(p.triangles));
      memory_of[kind].y.push_back(p.peak_mib);
    }
    lines.push_back(
        p.fixture + " " + p.cut +
        (p.step > 0 ? (p.cut == "curved" ? " x" + Fmt(p.step, "%.0f") : " at " + Fmt(p.step, "%.3g") + " m")
                    : "") +
        ": " + std::to_string(p.triangles) + " triangles, " + Fmt(p.seconds.wall, "%.3g") + " s, " +
        Fmt(p.peak_mib, "%.0f") + " MiB" + (p.ok ? ", rd shift " + shift : ", " + p.failure));
  }
  Chart memory = chart;
  memory.title = "Recover's peak memory against the model's triangles (one photo each)";
  memory.y_label = "MiB (largest resident set)";
  nlohmann::json slopes = nlohmann::json::object();
  for (const std::string& kind : kinds) {
    if (time_of[kind].x.size() < 2) continue;
    // The fitted slopes of log time and log memory on log triangles.
    const double time_slope = FitPowerLaw(time_of[kind].x, time_of[kind].y).slope;
    const double memory_slope = FitPowerLaw(memory_of[kind].x, memory_of[kind].y).slope;
    slopes[kind] = {{"seconds", time_slope}, {"peak_mib", memory_slope}};
    chart.series.push_back(time_of[kind]);
    memory.series.push_back(memory_of[kind]);
    lines.push_back(kind + ": fitted slope of time " + Fmt(time_slope, "%.3f") + ", of memory " +
                    Fmt(memory_slope, "%.3f") + " (log-log, against triangles)");
  }
  Section out;
  out.files = {{"tessellation.csv", table.Text(machine, s.quick)},
               {"tessellation.svg", LogLogSvg(chart)},
               {"tessellation_memory.svg", LogLogSvg(memory)}};
  out.summary = {{"rows", rows}, {"slopes", slopes}};
  for (const std::string& l : lines) out.lines.push_back("tessellation  " + l);
  return out;
}

}  // namespace lumiere
