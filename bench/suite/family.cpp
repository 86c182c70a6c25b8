#include <algorithm>
#include <map>

#include "bench/suite/common.h"
#include "core/io/image_io.h"

namespace lumiere {
namespace {

// ---------------------------------------------------------------- family
// `lumiere recover` on every room of the randomised family (fixtures/random/,
// rendered by fixtures/random/generate), each scored against its truth.json:
// which rung each observed object came out on against the truth's set of
// right rungs, its parameters' errors, and whether it is reliable but wrong.

struct ObjectScore {
  std::string half, room, object, truth, chosen, rungs;  // rungs: the truth's right ones, "|"-joined
  bool right = false, reliable = false, wrong = false, highlight = false;
  double rd = std::numeric_limits<double>::quiet_NaN();     // largest |rd - true| over channels
  double rs = rd, alpha = rd, direction = rd, texels = rd;  // |rs|, relative alpha, degrees, per-texel RMS
};

struct RoomScore {
  std::string half, room;
  double seconds = 0, rd_rms = std::numeric_limits<double>::quiet_NaN();  // over its diffuse objects
  std::string failure;
};

double Largest(const nlohmann::json& a, const nlohmann::json& b) {
  double e = 0;
  for (int c = 0; c < 3; ++c) e = std::max(e, std::abs(a[c].get<double>() - b[c].get<double>()));
  return e;
}

// The per-texel rd RMS of a recovered map against the truth's texels (both
// first row the top), the map read at the centre of each true texel.
double TexelRms(const std::filesystem::path& map, const std::filesystem::path& truth_map) {
  const Image got = ReadImageRgb(map, map.string());
  const nlohmann::json t = ReadJsonFile(truth_map.string(), truth_map.string());
  const int tw = t.at("texels")[0].get<int>(), th = t.at("texels")[1].get<int>();
  double squares = 0;
  int count = 0;
  for (int row = 0; row < th; ++row)
    for (int col = 0; col < tw; ++col) {
      const int x = std::min(got.width - 1, int((col + 0.5) / tw * got.width));
      const int y = std::min(got.height - 1, int((row + 0.5) / th * got.height));
      for (int c = 0; c < 3; ++c) {
        const double v = got.pixels[(size_t(y) * got.width + x) * 3 + c];
        if (!std::isfinite(v)) return std::numeric_limits<double>::quiet_NaN();  // a texel not seen
        squares += std::pow(v - t.at("rd")[row][col][c].get<double>(), 2), ++count;
      }
    }
  return count ? std::sqrt(squares / count) : std::numeric_limits<double>::quiet_NaN();
}

// The parameters' errors of object `o` (materials.json) against its truth t.
void Errors(const nlohmann::json& o, const nlohmann::json& t, ObjectScore* s) {
  if (o.contains("rd") && t.contains("rd")) s->rd = Largest(o["rd"], t["rd"]);
  if (o.contains("rs") && t.contains("rs")) s->rs = Largest(o["rs"], t["rs"]);
  std::vector<double> got, want;  // alphas, each against its own
  if (o.contains("alpha")) got = {o["alpha"].get<double>()};
  if (o.contains("alpha_x")) got = {o["alpha_x"].get<double>(), o["alpha_y"].get<double>()};
  if (t.contains("alpha")) want = {t["alpha"].get<double>()};
  if (t.contains("alpha_x")) want = {t["alpha_x"].get<double>(), t["alpha_y"].get<double>()};
  if (!got.empty() && !want.empty()) {
    s->alpha = 0;
    for (size_t k = 0; k < std::max(got.size(), want.size()); ++k)
      s->alpha = std::max(
          s->alpha, std::abs(got[std::min(k, got.size() - 1)] / want[std::min(k, want.size() - 1)] - 1));
  }
  if (o.contains("direction") && t.contains("direction") && !t["direction"].is_null()) {
    double dot = 0, a = 0, b = 0;
    for (int c = 0; c < 3; ++c) {
      const double x = o["direction"][c].get<double>(), y = t["direction"][c].get<double>();
      dot += x * y, a += x * x, b += y * y;
    }
    s->direction =
        std::acos(std::min(1.0, std::abs(dot) / std::sqrt(a * b))) * 180 / M_PI;  // either way along
  }
}

// Scores one recovered room (its materials.json `objects` against truth.json).
std::vector<ObjectScore> ScoreRoom(const std::string& half, const std::string& room,
                                   const std::filesystem::path& folder, const std::filesystem::path& out,
                                   const nlohmann::json& objects, const nlohmann::json& truth) {
  std::vector<ObjectScore> scores;
  const nlohmann::json& materials = truth.at("materials");
  for (const auto& [name, t] : materials.items()) {
    const std::string type = t.at("type").get<std::string>();
    if (type == "emitter" || !objects.contains(name)) continue;
    const nlohmann::json& o = objects.at(name);
    const std::string model = o.at("model").get<std::string>();
    if (model == "unobserved" || model == "emitter") continue;
    ObjectScore s;
    s.half = half, s.room = room, s.object = name, s.truth = type, s.chosen = model;
    std::vector<std::string> rungs = {type};
    if (truth.contains("right_rungs") && truth["right_rungs"].contains(name))
      rungs = truth["right_rungs"][name].get<std::vector<std::string>>();
    for (const std::string& r : rungs) s.rungs += (s.rungs.empty() ? "" : "|") + r;
    s.right = std::count(rungs.begin(), rungs.end(), model) > 0;
    s.reliable = o.value("reliable", true);
    s.highlight = truth.contains("highlight_visible") && truth["highlight_visible"].value(name, false);
    Errors(o, t, &s);
    if (type == "textured" && model == "textured" && o.contains("map"))
      s.texels = TexelRms(out / o["map"].get<std::string>(), folder / t.at("map").get<std::string>());
    auto over = [](double e, double bound) { return !std::isnan(e) && e > bound; };
    // Wrong: the definition (a rung outside the set, rd or rs off by
    // more than 0.05, alpha by more than 25%, the direction by more than 5 degrees).
    s.wrong = !s.right || over(s.rd, 0.05) || over(s.rs, 0.05) || over(s.alpha, 0.25) || over(s.direction, 5);
    scores.push_back(s);
  }
  return scores;
}

double Quantile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(std::ceil(q * v.size())) - (q > 0 ? 1 : 0))];
}

std::string Cell(double v, const char* format = "%.4f") {
  return std::isnan(v) ? std::string() : Fmt(v, format);
}

// The rooms of one half: fixtures/random/HALF/random_* with a truth.json, by name.
std::vector<std::filesystem::path> Rooms(const std::filesystem::path& fixtures, const std::string& half) {
  std::vector<std::filesystem::path> rooms;
  const std::filesystem::path folder = fixtures / "random" / half;
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) return rooms;
  for (const auto& entry : std::filesystem::directory_iterator(folder))
    if (entry.path().filename().string().rfind("random_", 0) == 0 &&
        std::filesystem::exists(entry.path() / "truth.json"))
      rooms.push_back(entry.path());
  std::sort(rooms.begin(), rooms.end());
  return rooms;
}

// The tables, the chart and the summary of the scored rooms.
Section FamilyReport(const BenchSettings& s, const Machine& machine, bool none,
                     const std::vector<ObjectScore>& objects, const std::vector<RoomScore>& rooms) {
  Table per_object;
  per_object.notes = {
      "each observed object of each room of the randomised family (fixtures/random/, a whole `lumiere "
      "recover` "
      "per room) against its truth.json: right_rungs the truth's set (its own rung, and where its highlight "
      "cannot show the lower ones that explain it)",
      "rd, rs: the largest |value - true| over channels; alpha: the largest |alpha / true - 1|; direction: "
      "degrees between the brushing directions; texels: the per-texel rd RMS of a textured map; wrong: a "
      "rung "
      "outside the set, rd or rs off by more than 0.05, alpha by more than 25% or the direction by more than "
      "5 "
      "degrees"};
  per_object.columns = {"half",   "room",  "object",   "truth",         "right_rungs",
                        "chosen", "right", "reliable", "wrong",         "highlight",
                        "rd",     "rs",    "alpha",    "direction_deg", "texels"};
  for (const ObjectScore& o : objects)
    per_object.rows.push_back({o.half, o.room, o.object, o.truth, o.rungs, o.chosen, o.right ? "1" : "0",
                               o.reliable ? "1" : "0", o.wrong ? "1" : "0", o.highlight ? "1" : "0",
                               Cell(o.rd), Cell(o.rs), Cell(o.alpha), Cell(o.direction, "%.2f"),
                               Cell(o.texels)});
  if (none) per_object.notes.push_back("no rooms: fixtures/random/generate renders them");
  Table per_room;
  per_room.notes = {
      "seconds: the whole recover process; rd_rms: over the room's diffuse objects (every channel)"};
  per_room.columns = {"half", "room", "seconds", "rd_rms", "failure"};
  for (const RoomScore& r : rooms)
    per_room.rows.push_back({r.half, r.room, Fmt(r.seconds, "%.2f"), Cell(r.rd_rms), r.failure});
  // The confusion matrix: true rung (the object's own) x chosen, per half.
  std::map<std::tuple<std::string, std::string, std::string>, int> confusion;
  for (const ObjectScore& o : objects) ++confusion[{o.half, o.truth, o.chosen}];
  Table matrix;
  matrix.notes = {"objects per (half, true rung, chosen rung)"};
  matrix.columns = {"half", "truth", "chosen", "objects"};
  for (const auto& [key, count] : confusion)
    matrix.rows.push_back({std::get<0>(key), std::get<1>(key), std::get<2>(key), std::to_string(count)});

  nlohmann::json summary = nlohmann::json::object();
  std::vector<std::string> lines;
  Chart chart;
  chart.title = "Diffuse rd RMS per room of the randomised family, rooms sorted";
  chart.x_label = "room (sorted by its rd RMS)";
  chart.y_label = "diffuse rd RMS";
  chart.notes = {
      "a whole `lumiere recover` per room; rooms whose diffuse objects are all unobserved left out",
      machine.Line()};
  for (const std::string half : {"tuning", "validation"}) {
    std::vector<double> rms, seconds, glossy_alpha, directions, texels;
    int observed = 0, right = 0, reliable = 0, wrong_reliable = 0, glossy = 0, alpha_ok = 0, brushed = 0,
        direction_ok = 0, failed = 0;
    for (const RoomScore& r : rooms)
      if (r.half == half) {
        rms.push_back(r.rd_rms), seconds.push_back(r.seconds);
        failed += !r.failure.empty();
      }
    for (const ObjectScore& o : objects) {
      if (o.half != half) continue;
      ++observed, right += o.right, reliable += o.reliable, wrong_reliable += o.reliable && o.wrong;
      if (o.highlight && (o.truth == "isotropic" || o.truth == "anisotropic")) {
        ++glossy;
        alpha_ok += !std::isnan(o.alpha) && o.alpha <= 0.25;
      }
      if (o.highlight && o.truth == "anisotropic") {
        ++brushed;
        direction_ok += !std::isnan(o.direction) && o.direction <= 5;
      }
      if (!std::isnan(o.texels)) texels.push_back(o.texels);
    }
    if (seconds.empty()) continue;
    ChartSeries series{half, {}, {}, false, false};
    std::vector<double> sorted = rms;
    sorted.erase(std::remove_if(sorted.begin(), sorted.end(), [](double x) { return std::isnan(x); }),
                 sorted.end());
    std::sort(sorted.begin(), sorted.end());
    for (size_t k = 0; k < sorted.size(); ++k)
      series.x.push_back(double(k + 1)), series.y.push_back(sorted[k]);
    chart.series.push_back(series);
    const double share = observed ? double(right) / observed : 0,
                 flagged = observed ? 1 - double(reliable) / observed : 0;
    summary[half] = {{"rooms", seconds.size()},
                     {"failed_rooms", failed},
                     {"observed_objects", observed},
                     {"on_a_right_rung", share},
                     {"reliable_but_wrong", wrong_reliable},
                     {"flagged_unreliable", flagged},
                     {"rd_rms_median_room", Quantile(rms, 0.5)},
                     {"rd_rms_p90_room", Quantile(rms, 0.9)},
                     {"glossy_with_highlight", glossy},
                     {"alpha_within_25_percent", alpha_ok},
                     {"brushed_with_highlight", brushed},
                     {"direction_within_5_deg", direction_ok},
                     {"texel_rms_largest",
                      texels.empty() ? nlohmann::json(nullptr) : nlohmann::json(Quantile(texels, 1.0))},
                     {"seconds_median", Quantile(seconds, 0.5)}};
    lines.push_back(half + ": " + std::to_string(seconds.size()) + " rooms, " + std::to_string(observed) +
                    " observed objects, " + Fmt(100 * share, "%.0f") + "% on a right rung, " +
                    std::to_string(wrong_reliable) + " reliable but wrong, " + Fmt(100 * flagged, "%.0f") +
                    "% flagged, rd RMS median room " + Cell(Quantile(rms, 0.5)) + " (90th " +
                    Cell(Quantile(rms, 0.9)) + "), alpha within 25% " + std::to_string(alpha_ok) + "/" +
                    std::to_string(glossy) + ", median " + Fmt(Quantile(seconds, 0.5), "%.2f") + " s");
  }
  if (none) lines.push_back("no rooms (fixtures/random/generate renders them)");
  Section out;
  out.files = {{"family.csv", per_object.Text(machine, s.quick)},
               {"family_rooms.csv", per_room.Text(machine, s.quick)},
               {"family_confusion.csv", matrix.Text(machine, s.quick)},
               {"family.svg", LogLogSvg(chart)}};
  out.summary = summary;
  for (const std::string& l : lines) out.lines.push_back("family        " + l);
  return out;
}

}  // namespace

Section Family(const BenchSettings& s, const Machine& machine, Steps& steps) {
  // --quick: the first two tuning rooms; the full run: every room of both halves.
  std::vector<std::pair<std::string, std::filesystem::path>> rooms;
  for (const std::string half : {"tuning", "validation"}) {
    std::vector<std::filesystem::path> found = Rooms(s.fixtures, half);
    if (s.quick) {
      if (half != "tuning") continue;
      found.resize(std::min<size_t>(found.size(), 2));
    }
    for (const auto& r : found) rooms.push_back({half, r});
  }
  std::vector<ObjectScore> objects;
  std::vector<RoomScore> room_scores;
  for (size_t k = 0; k < rooms.size(); ++k) {
    steps.Step("family", k, rooms.size());
    const auto& [half, folder] = rooms[k];
    TempDir dir;
    RoomScore room;
    room.half = half, room.room = folder.filename().string();
    const ChildRun run =
        RunChild(LumiereExecutable(),
                 {"recover", (folder / "bundle").string(), "--out", (dir.path() / "r").string(), "--quiet"},
                 Environment(), dir.path() / "recover.log", steps.Stage("family"));
    room.seconds = run.seconds.wall;
    if (!run.ok) {
      room.failure = run.failure;
      room_scores.push_back(room);
      continue;
    }
    const nlohmann::json truth =
        ReadJsonFile((folder / "truth.json").string(), (folder / "truth.json").string());
    const nlohmann::json m = ReadJsonFile((dir.path() / "r/materials.json").string(), "materials.json");
    const std::vector<ObjectScore> scored =
        ScoreRoom(half, room.room, folder, dir.path() / "r", m.at("objects"), truth);
    double squares = 0;
    int channels = 0;
    for (const ObjectScore& o : scored)
      if (o.truth == "diffuse" && m["objects"][o.object].contains("rd"))
        for (int c = 0; c < 3; ++c) {
          const double e = m["objects"][o.object]["rd"][c].get<double>() -
                           truth["materials"][o.object]["rd"][c].get<double>();
          squares += e * e, ++channels;
        }
    if (channels) room.rd_rms = std::sqrt(squares / channels);
    objects.insert(objects.end(), scored.begin(), scored.end());
    room_scores.push_back(room);
  }
  steps.Done();
  return FamilyReport(s, machine, rooms.empty(), objects, room_scores);
}

}  // namespace lumiere
