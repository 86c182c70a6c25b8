#include "bench/suite/common.h"

namespace lumiere {
namespace {

// ---------------------------------------------------------------- item 4
// Recovery accuracy against `recover --budget` (core/render/budget.h), per rung:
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

}  // namespace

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
      const ChildRun run = RunChild(LumiereExecutable(), args, Environment(), out.path() / "recover.log",
                                    steps.Stage("recovery budget"));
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
      "(docs/budget.md)",
      "diffuse_rd_rms: over the diffuse objects recovered diffuse; mirror_rs_error: the largest |rs - true| "
      "of the "
      "specular and diffuse_specular objects on their rung; ward_alpha_error: the largest |alpha / true - 1| "
      "of the "
      "isotropic ones; right_rungs: objects on their true rung of the observed ones (empty: none of that "
      "rung)"};
  table.notes.push_back(
      "glossy_samples: k of the ladder's plan (k^2 a triangle; core/inverse/ladder.h), empty where nothing "
      "climbed; "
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

}  // namespace lumiere
