// Calibrating the camera from the page (docs/api.md, "Calibration"): views
// of a chessboard or an aprilgrid taken from the preview, the calibrate
// pipeline on them (pipeline/calibrate.h), and a new scene version with the
// camera.json it wrote.
#include "calib/intrinsics.h"
#include "core/base/error.h"
#include "core/base/json_field.h"
#include "core/base/output_folder.h"
#include "core/base/text_file.h"
#include "pipeline/calibrate.h"
#include "service/context.h"

namespace lumiere::service {
namespace {

namespace fs = std::filesystem;

constexpr size_t kMaxViews = 60;

fs::path CalibrationDir(Context& c) { return c.store.data() / "calibration"; }

std::vector<fs::path> Views(Context& c) {
  std::vector<fs::path> views;
  std::error_code error;
  for (const auto& e : fs::directory_iterator(CalibrationDir(c) / "views", error))
    if (e.is_regular_file() && e.path().extension() == ".jpg") views.push_back(e.path());
  std::sort(views.begin(), views.end());
  return views;
}

// The target a request names: {"chessboard": "9x6", "square": 0.025} or
// {"aprilgrid": "6x6", "tag_size": 0.088, "spacing": 0.3}, and optional
// "fix_aspect_ratio", "fix_k3".
CalibrateRequest ParseTarget(const std::string& body) {
  const std::string file = "the request body";
  const nlohmann::json doc = ParseJson(body.empty() ? "{}" : body, file);
  const JsonField root(doc, file);
  root.ExpectObject();
  static const std::set<std::string> known = {"chessboard", "square",           "aprilgrid", "tag_size",
                                              "spacing",    "fix_aspect_ratio", "fix_k3"};
  for (const auto& [key, value] : doc.items())
    if (!known.count(key))
      root[key].Error(
          "unknown field (expected one of chessboard, square, aprilgrid, tag_size, "
          "spacing, fix_aspect_ratio, fix_k3)");
  CalibrateRequest request;
  if (auto board = root.Optional("chessboard")) {
    request.chessboard = board->String();
    request.square = root["square"].PositiveNumber();
  } else if (auto grid = root.Optional("aprilgrid")) {
    request.aprilgrid = grid->String();
    request.tag_size = root["tag_size"].PositiveNumber();
    request.spacing = root["spacing"].PositiveNumber();
  } else {
    root.Error(
        "expected a target: \"chessboard\" (with \"square\") or \"aprilgrid\" (with \"tag_size\", "
        "\"spacing\")");
  }
  if (auto f = root.Optional("fix_aspect_ratio")) request.calibration.fix_aspect_ratio = f->Boolean();
  if (auto f = root.Optional("fix_k3")) request.calibration.fix_k3 = f->Boolean();
  return request;
}

nlohmann::json Summary(Context& c) {
  nlohmann::json views = nlohmann::json::array();
  for (const fs::path& v : Views(c)) views.push_back(v.filename().string());
  nlohmann::json out = {{"views", views}, {"max_views", kMaxViews}, {"camera", nullptr}};
  if (fs::is_regular_file(CalibrationDir(c) / "camera.json"))
    out["camera"] = ReadJsonFile((CalibrationDir(c) / "camera.json").string(), "camera.json");
  return out;
}

void TakeView(Context& c, httplib::Response& res) {
  std::lock_guard lock(c.calibrating);
  const std::vector<fs::path> views = Views(c);
  if (views.size() >= kMaxViews)
    return SendError(res, 409, "already " + std::to_string(kMaxViews) + " views: calibrate, or start again");
  std::shared_ptr<const PreviewFrame> frame = c.preview.Latest();
  if (!frame) return SendError(res, 503, "no preview frame yet");
  fs::create_directories(CalibrationDir(c) / "views");
  char name[32];
  std::snprintf(name, sizeof name, "view-%03zu.jpg",
                views.empty() ? size_t(0) : std::stoul(views.back().stem().string().substr(5)) + 1);
  WriteFileAtomic(CalibrationDir(c) / "views" / name, frame->jpeg);
  SendJson(res, 201,
           {{"view", name},
            {"views", views.size() + 1},
            {"sequence", frame->sequence},
            {"source_frame", frame->source_frame}});
}

void Calibrate(Context& c, const std::string& body, httplib::Response& res) {
  CalibrateRequest request;
  try {
    request = ParseTarget(body);
  } catch (const InputError& e) {
    return SendError(res, 400, e.what());
  }
  std::unique_lock lock(c.calibrating, std::try_to_lock);
  if (!lock) return SendError(res, 409, "a calibration is running");
  for (const fs::path& v : Views(c)) request.inputs.push_back(v.string());
  if (request.inputs.empty())
    return SendError(res, 400, "no views yet: take views of the target first (POST /api/calibration/views)");
  request.out = (CalibrationDir(c) / "camera.json").string();
  try {
    SilentProgress quiet(CancelToken([&c] { return c.stopping.load(); }));
    const CalibrateResult result = CalibrateCamera(request, quiet);
    SendJson(res, 200, {{"camera", result.camera}, {"summary", result.summary}});
  } catch (const InputError& e) {
    SendError(res, 400, e.what());
  } catch (const std::invalid_argument& e) {  // the target's options (calib/intrinsics.h)
    SendError(res, 400, e.what());
  } catch (const CalibrationError& e) {  // too few usable views, a degenerate set
    SendError(res, 400, e.what());
  }
}

// A new scene version: the newest with camera.json from the calibration.
void Apply(Context& c, httplib::Response& res) {
  std::lock_guard lock(c.calibrating);
  const fs::path camera = CalibrationDir(c) / "camera.json";
  if (!fs::is_regular_file(camera))
    return SendError(res, 409, "no calibration yet: POST /api/calibration first");
  const int latest = c.store.LatestScene();
  if (latest == 0) return SendError(res, 409, "no scene to give the calibration to: upload one first");
  std::lock_guard scenes(c.scenes);
  const fs::path staging = c.store.data() / "scenes" / (".deleted-calibrated-" + std::to_string(::getpid()));
  fs::remove_all(staging);
  fs::create_directories(staging);
  const RemovedOnExit cleanup{staging};
  for (const auto& e : fs::directory_iterator(c.store.SceneDir(latest))) {
    const std::string name = e.path().filename().string();
    if (name == "version.json" || name == kOutputMarker || name == "camera.json") continue;
    fs::copy(e.path(), staging / name, fs::copy_options::recursive);
  }
  fs::copy_file(camera, staging / "camera.json");
  const int version = c.store.AddScene(staging, /*move=*/true);
  c.preview.SetLayout(ReadTagLayout(c.store.SceneDir(version)));
  SendJson(res, 201, {{"version", version}, {"from_version", latest}});
}

}  // namespace

void AddCalibrationRoutes(httplib::Server& server, Context& c) {
  server.Get("/api/calibration",
             [&c](const httplib::Request&, httplib::Response& res) { SendJson(res, 200, Summary(c)); });
  server.Post("/api/calibration/views", WithBody([&c](const httplib::Request&, const std::string&,
                                                      httplib::Response& res) { TakeView(c, res); }));
  server.Delete("/api/calibration/views",
                WithBody([&c](const httplib::Request&, const std::string&, httplib::Response& res) {
                  std::lock_guard lock(c.calibrating);
                  for (const fs::path& v : Views(c)) fs::remove(v);
                  res.status = 204;
                }));
  server.Post("/api/calibration", WithBody([&c](const httplib::Request&, const std::string& body,
                                                httplib::Response& res) { Calibrate(c, body, res); }));
  server.Post("/api/calibration/apply", WithBody([&c](const httplib::Request&, const std::string&,
                                                      httplib::Response& res) { Apply(c, res); }));
}

}  // namespace lumiere::service
