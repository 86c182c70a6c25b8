#include "service/jobs.h"

#include <chrono>

#include "capture/capture_session.h"
#include "capture/devices.h"
#include "core/base/error.h"
#include "core/base/json_field.h"
#include "core/base/seconds.h"
#include "service/worker.h"

namespace lumiere {
namespace {

constexpr size_t kMaxLines = 200;  // notes and warnings kept in a record

void AddLine(nlohmann::json& record, const char* key, const std::string& line) {
  nlohmann::json& lines = record[key];
  if (!lines.is_array()) lines = nlohmann::json::array();
  if (lines.size() < kMaxLines) lines.push_back(line);
}

}  // namespace

nlohmann::json CaptureRequest::AsJson() const {
  nlohmann::json out = {{"bracket", bracket}, {"budget", budget}};
  out["frames"] = frames ? nlohmann::json(*frames) : nlohmann::json(nullptr);
  out["exposure_us"] = exposure_us ? nlohmann::json(*exposure_us) : nlohmann::json(nullptr);
  out["gain"] = gain ? nlohmann::json(*gain) : nlohmann::json(nullptr);
  return out;
}

CaptureRequest ParseCaptureRequest(const std::string& body) {
  const std::string file = "the request body";
  const nlohmann::json doc = body.empty() ? nlohmann::json::object() : ParseJson(body, file);
  const JsonField root(doc, file);
  root.ExpectObject();
  for (const auto& [key, value] : doc.items())
    if (key != "frames" && key != "exposure_us" && key != "gain" && key != "bracket" && key != "budget")
      root[key].Error("unknown field (expected frames, exposure_us, gain, bracket, budget)");
  CaptureRequest request;
  if (auto f = root.Optional("frames")) {
    request.frames = f->NonNegativeInteger();
    if (*request.frames > 1000) f->Error("at most 1000 frames a capture");
  }
  if (auto e = root.Optional("exposure_us")) request.exposure_us = e->PositiveNumber();
  if (auto g = root.Optional("gain")) {
    request.gain = g->Number();
    if (*request.gain < 0) g->Fail("a gain >= 0");
  }
  if (auto b = root.Optional("bracket")) {
    if (b->ArraySize() > 9) b->Error("at most 9 stops");
    for (size_t i = 0; i < b->ArraySize(); ++i) {
      const double stop = (*b)[i].Number();
      if (stop < -16 || stop > 16) (*b)[i].Fail("a stop within -16..16");
      request.bracket.push_back(stop);
    }
    if (!request.bracket.empty() && !request.exposure_us) b->Error("a bracket needs exposure_us (its base)");
  }
  if (auto b = root.Optional("budget")) {
    request.budget = b->Number();
    if (request.budget < 0 || request.budget > 3600) b->Fail("seconds within 0..3600 (0: no budget)");
  }
  return request;
}

Jobs::Jobs(Store& store, Preview& preview, JobSettings settings)
    : store_(store), preview_(preview), settings_(std::move(settings)) {}

Jobs::~Jobs() { Shutdown(); }

std::string Jobs::Submit(const CaptureRequest& request) {
  std::lock_guard lock(mutex_);
  if (shutting_down_) throw Busy("the service is stopping");
  if (live_) throw Busy("capture " + live_->value("id", "") + " is running");
  const int scene = store_.LatestScene();
  if (scene == 0) throw std::runtime_error("no scene: upload one (PUT /api/scene) or start with --scene");
  const std::vector<std::string> removed = store_.EnsureFree(settings_.keep_free);
  if (thread_.joinable()) thread_.join();  // the last job's thread, finished
  nlohmann::json record = {{"id", store_.NewCaptureId()},
                           {"created", UtcNow()},
                           {"state", kQueued},
                           {"stage", "queued"},
                           {"fraction", 0},
                           {"scene_version", scene},
                           {"options", request.AsJson()},
                           {"source", settings_.source}};
  if (!removed.empty()) record["removed_for_space"] = removed;
  store_.WriteRecord(record);
  live_ = record;
  cancel_ = false;
  ++version_;
  changed_.notify_all();
  thread_ = std::thread([this, record, request] { Run(record, request); });
  return record["id"];
}

bool Jobs::Cancel(const std::string& id) {
  std::lock_guard lock(mutex_);
  if (!live_ || live_->value("id", "") != id) return false;
  cancel_ = true;
  (*live_)["cancel_requested"] = true;
  ++version_;
  changed_.notify_all();
  return true;
}

std::optional<std::string> Jobs::Running() const {
  std::lock_guard lock(mutex_);
  if (!live_) return std::nullopt;
  return live_->value("id", "");
}

std::optional<nlohmann::json> Jobs::Status(const std::string& id) const {
  {
    std::lock_guard lock(mutex_);
    if (live_ && live_->value("id", "") == id) return live_;
  }
  return store_.Record(id);
}

uint64_t Jobs::WaitChange(uint64_t seen, std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  changed_.wait_for(lock, timeout, [&] { return version_ != seen || shutting_down_; });
  return version_;
}

void Jobs::Shutdown() {
  {
    std::lock_guard lock(mutex_);
    shutting_down_ = true;
    cancel_ = true;
    changed_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
}

void Jobs::Update(nlohmann::json& record, bool persist) {
  {
    std::lock_guard lock(mutex_);
    if (live_ && live_->value("cancel_requested", false)) record["cancel_requested"] = true;
    live_ = record;
    ++version_;
    changed_.notify_all();
  }
  if (persist) store_.WriteRecord(record);
}

void Jobs::Capture(nlohmann::json& record, const CaptureRequest& request) {
  record["state"] = kCapturing;
  record["stage"] = "capture";
  Update(record, true);
  CaptureOptions options;
  const bool replay = settings_.source.rfind("replay:", 0) == 0;
  options.frames = request.frames.value_or(replay ? 0 : 1);
  options.exposure_us = request.exposure_us;
  options.gain = request.gain;
  options.bracket_stops = request.bracket;
  options.scene = store_.SceneDir(record["scene_version"].get<int>());
  // The camera is the capture's until it ends, however it ends.
  struct Resume {
    Preview& preview;
    ~Resume() { preview.Resume(); }
  } resume{preview_};
  preview_.Pause();
  std::unique_ptr<FrameSource> source = OpenFrameSource(settings_.source, settings_.width, false);
  const size_t expected =
      options.frames > 0 ? size_t(options.frames) * std::max<size_t>(1, request.bracket.size()) : 0;
  size_t taken = 0;
  auto last = std::chrono::steady_clock::now();
  const CaptureSummary summary =
      RunCapture(*source, options, store_.CaptureDir(record["id"]) / "bundle", [&] {
        ++taken;
        if (expected) record["fraction"] = std::min(1.0, double(taken) / double(expected));
        record["frames_taken"] = taken;
        if (std::chrono::steady_clock::now() - last > std::chrono::milliseconds(200)) {
          last = std::chrono::steady_clock::now();
          Update(record, false);
        }
        return cancel_.load();
      });
  record["capture"] = {{"frames", summary.frames},
                       {"dropped", summary.dropped},
                       {"seconds", summary.seconds},
                       {"device", source->Device()}};
  if (!summary.ended.empty()) record["capture"]["ended"] = summary.ended;
}

WorkerProcess& Jobs::Worker() {
  if (!worker_ || worker_->ended())
    worker_ = std::make_unique<WorkerProcess>(settings_.executable, store_.data() / "worker.log");
  return *worker_;
}

void Jobs::Warm() {
  try {
    Worker();
  } catch (const std::exception&) {
    worker_.reset();  // the next job tries again, and says why
  }
}

void Jobs::Recover(nlohmann::json& record, const CaptureRequest& request) {
  const std::filesystem::path dir = store_.CaptureDir(record["id"]);
  record["state"] = kRecovering;
  record["stage"] = "start";
  record["fraction"] = 0;
  Update(record, true);
  WorkerProcess& worker = Worker();
  const nlohmann::json job = {{"bundle", (dir / "bundle").string()},
                              {"out", (dir / "out").string()},
                              {"log", (dir / "recover.log").string()},
                              {"budget", request.budget},
                              {"max_memory_gib", settings_.max_memory_gib}};
  std::optional<std::chrono::steady_clock::time_point> terminated;
  nlohmann::json error = nlohmann::json::object();
  bool result = false;
  auto last_write = std::chrono::steady_clock::now();
  const bool sent = worker.Send(job);
  while (sent && !worker.ended() && !result && error.empty()) {
    if (cancel_ && !terminated) {
      worker.Terminate();
      terminated = std::chrono::steady_clock::now();
    }
    if (terminated && std::chrono::steady_clock::now() - *terminated > settings_.kill_after) worker.Kill();
    std::optional<nlohmann::json> event = worker.NextEvent(std::chrono::milliseconds(250));
    if (!event) continue;
    const std::string kind = event->value("event", "");
    bool persist = false;
    if (kind == "stage") {
      persist = record["stage"] != (*event)["stage"];
      record["stage"] = (*event)["stage"];
      record["fraction"] = event->value("fraction", 0.0);
    } else if (kind == "note" || kind == "warning") {
      AddLine(record, kind == "note" ? "notes" : "warnings", event->value("line", ""));
    } else if (kind == "result") {
      record["result"] = {
          {"objects", (*event)["objects"]}, {"stages", (*event)["stages"]}, {"reused", (*event)["reused"]}};
      result = true;
    } else if (kind == "error") {
      error = *event;
    }
    if (std::chrono::steady_clock::now() - last_write > std::chrono::seconds(1)) persist = true;
    if (persist) last_write = std::chrono::steady_clock::now();
    Update(record, persist);
  }
  std::string how = "ended";
  if (!sent || worker.ended() || terminated) {
    if (terminated && !worker.ended()) {
      // Cancelled: the worker stops at its next progress report and exits.
      while (!worker.ended() && std::chrono::steady_clock::now() - *terminated < settings_.kill_after)
        worker.NextEvent(std::chrono::milliseconds(250));
      if (!worker.ended()) worker.Kill();
    }
    worker.Wait(&how);
    worker_.reset();
  }
  if (result) {
    record["state"] = kDone;
    record["stage"] = "done";
    record["fraction"] = 1;
  } else if (cancel_ || error.value("kind", "") == "cancelled") {
    record["state"] = kCancelled;
    record["error"] = "cancelled during recovery; the bundle is kept, no recovery was written";
  } else {
    record["state"] = kFailed;
    record["error"] = !error.empty() ? error.value("message", "")
                                     : "the recovery process " + how + " (its log: recover.log)";
    if (!error.empty()) record["error_kind"] = error.value("kind", "");
  }
}

void Jobs::Run(nlohmann::json record, CaptureRequest request) {
  const auto start = SteadyClock::now();
  try {
    Capture(record, request);
    if (cancel_) throw Cancelled("cancelled after the capture; the bundle is kept");
    Recover(record, request);
    if (!shutting_down_) Warm();  // a worker that ended is replaced before the next job
  } catch (const Cancelled& e) {
    record["state"] = kCancelled;
    record["error"] = e.what();
  } catch (const std::exception& e) {
    record["state"] = kFailed;
    record["error"] = e.what();
  }
  record["finished"] = UtcNow();
  record["seconds"] = SecondsSince(start);
  record.erase("cancel_requested");
  try {
    store_.WriteRecord(record);
  } catch (const std::exception& e) {
    record["error"] = std::string("the record could not be written: ") + e.what();
  }
  std::lock_guard lock(mutex_);
  live_.reset();
  ++version_;
  changed_.notify_all();
}

}  // namespace lumiere
