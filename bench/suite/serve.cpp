// `lumiere serve` under load (docs/appliance.md, "Goals"): preview frames to
// several viewers while idle and while a recovery runs, the tag overlay's
// time, the time from POST /api/captures to materials.json (a first capture
// and a second from the same place), and the service's peak memory, with 20
// viewers and 5 API pollers as the load. The service is a child process; the
// clients are cpp-httplib's, in threads of this one.
#include <httplib.h>
#undef _res  // <resolv.h>'s macro, which Eigen uses as a name (service/http.h)

#include <atomic>
#include <mutex>

#include "bench/suite/common.h"

extern char** environ;

namespace lumiere {
namespace {

// ---------------------------------------------------------------- serve
// A `lumiere serve` child on a free loopback port.
class ServiceChild {
 public:
  ServiceChild(const std::filesystem::path& bundle, const std::filesystem::path& data,
               const std::filesystem::path& log) {
    int out[2];
    if (::pipe(out) != 0) throw std::runtime_error("pipe");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, out[0]);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    const std::string exe = LumiereExecutable().string();
    std::vector<std::string> args = {exe,        "serve",         "--source", "replay:" + bundle.string(),
                                     "--scene",  bundle.string(), "--data",   data.string(),
                                     "--listen", "127.0.0.1:0"};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int spawned = posix_spawn(&pid_, exe.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(out[1]);
    if (spawned != 0) throw std::runtime_error("cannot start " + exe + " serve");
    std::string text;
    char c;
    while (::read(out[0], &c, 1) == 1) {
      text += c;
      const size_t at = text.find("listening on http://127.0.0.1:");
      if (at != std::string::npos && c == '\n') {
        port_ = std::stoi(text.substr(at + 30));
        break;
      }
    }
    out_ = out[0];
    if (port_ == 0) throw std::runtime_error("lumiere serve did not start: " + LastLine(log));
  }
  ~ServiceChild() {
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    ::close(out_);
  }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int port_ = 0, out_ = -1;
};

// A /proc/PID/status field in MiB (VmHWM: the peak resident set; VmRSS: now).
double StatusMib(pid_t pid, const std::string& field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(field + ":", 0) == 0) return std::stod(line.substr(field.size() + 1)) / 1024;
  return 0;
}

std::vector<pid_t> ChildrenOf(pid_t parent) {
  std::vector<pid_t> out;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "stat");
    std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream fields(stat.substr(close + 2));
    std::string state;
    pid_t ppid = 0;
    fields >> state >> ppid;
    if (ppid == parent) out.push_back(pid_t(std::stoi(name)));
  }
  return out;
}

// Viewers of the MJPEG stream and pollers of the API, each a thread, until Stop().
class Load {
 public:
  Load(int port, int viewers, int pollers) : frames_(size_t(viewers)) {
    for (int i = 0; i < viewers; ++i) threads_.emplace_back([this, port, i] { View(port, size_t(i)); });
    for (int i = 0; i < pollers; ++i) threads_.emplace_back([this, port, i] { Poll(port, i); });
  }
  ~Load() { Stop(); }
  void Stop() {
    stop_ = true;
    for (std::thread& t : threads_)
      if (t.joinable()) t.join();
  }
  std::vector<uint64_t> Frames() const {
    std::vector<uint64_t> out;
    for (const auto& f : frames_) out.push_back(f.load());
    return out;
  }
  uint64_t failures() const { return failures_; }
  uint64_t requests() const { return requests_; }

 private:
  void View(int port, size_t i) {
    httplib::Client client("127.0.0.1", port);
    client.set_read_timeout(10, 0);
    std::string tail;
    const auto result = client.Get("/api/preview.mjpg", [&](const char* data, size_t n) {
      // Count the boundaries, also those split across two chunks.
      std::string seen = tail + std::string(data, n);
      for (size_t at = seen.find("--lumiereframe"); at != std::string::npos;
           at = seen.find("--lumiereframe", at + 1))
        ++frames_[i];
      tail = seen.substr(seen.size() > 13 ? seen.size() - 13 : 0);
      return !stop_.load();
    });
    if (!stop_ && (!result || result->status != 200)) ++failures_;
  }
  void Poll(int port, int i) {
    httplib::Client client("127.0.0.1", port);
    client.set_read_timeout(10, 0);
    const char* paths[] = {"/api/status", "/api/tags", "/api/captures", "/api/snapshot.jpg"};
    for (int k = i; !stop_; ++k) {
      const auto r = client.Get(paths[k % 4]);
      ++requests_;
      if (!r || r->status != 200) ++failures_;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  std::vector<std::atomic<uint64_t>> frames_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> failures_{0}, requests_{0};
  std::vector<std::thread> threads_;
};

double MinFps(const std::vector<uint64_t>& before, const std::vector<uint64_t>& after, double seconds) {
  double low = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < after.size(); ++i) low = std::min(low, double(after[i] - before[i]) / seconds);
  return after.empty() ? 0 : low;
}

// POST /api/captures, then polls until the capture ends: its seconds, the
// worker's peak resident set, and the viewers' lowest frame rate while it
// recovered (when `load` runs).
struct CaptureRun {
  bool ok = false;
  std::string failure;
  double seconds = 0, worker_peak_mib = 0, recovering_fps = 0;
};

CaptureRun Capture(const ServiceChild& service, const Load* load) {
  httplib::Client client("127.0.0.1", service.port());
  CaptureRun run;
  const auto start = Clock::now();
  const auto posted = client.Post("/api/captures", "{}", "application/json");
  if (!posted || posted->status != 202) {
    run.failure = posted ? posted->body : "no answer";
    return run;
  }
  const std::string id = nlohmann::json::parse(posted->body).at("id");
  std::vector<uint64_t> at_recovery;
  Clock::time_point recovery_start{};
  for (;;) {
    const auto r = client.Get("/api/captures/" + id);
    if (!r || r->status != 200) {
      run.failure = "the record went missing";
      return run;
    }
    const nlohmann::json record = nlohmann::json::parse(r->body);
    const std::string state = record.value("state", "");
    if (state == "recovering" && at_recovery.empty() && load) {
      at_recovery = load->Frames();
      recovery_start = Clock::now();
    }
    for (pid_t child : ChildrenOf(service.pid()))
      run.worker_peak_mib = std::max(run.worker_peak_mib, StatusMib(child, "VmRSS"));
    if (state == "done" || state == "failed" || state == "cancelled") {
      run.seconds = SecondsSince(start);
      run.ok = state == "done";
      if (!run.ok) run.failure = record.value("error", state);
      if (load && !at_recovery.empty())
        run.recovering_fps = MinFps(at_recovery, load->Frames(), SecondsSince(recovery_start));
      return run;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

struct Row {
  std::string room, metric;
  double value = 0;
  std::string goal;
  std::string unit;
};

}  // namespace

Section Serve(const BenchSettings& s, const Machine& machine, Steps& steps) {
  const double idle_s = s.quick ? 3 : 15, load_s = s.quick ? 4 : 30;
  std::vector<Row> rows;
  std::vector<std::string> failures;
  std::vector<std::string> rooms = {"room_diffuse"};
  if (!s.quick) rooms.push_back("room_ladder");
  for (size_t k = 0; k < rooms.size(); ++k) {
    const std::string& room = rooms[k];
    steps.Step("serve", k, rooms.size());
    TempDir dir;
    ServiceChild service(s.fixtures / room / "bundle", dir.path() / "data", dir.path() / "serve.log");
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the first frames
    {
      Load five(service.port(), 5, 0);
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      const std::vector<uint64_t> before = five.Frames();
      std::this_thread::sleep_for(std::chrono::duration<double>(idle_s));
      rows.push_back({room, "preview fps, 5 viewers, idle (lowest)", MinFps(before, five.Frames(), idle_s),
                      ">= 15", "frames/s"});
      httplib::Client client("127.0.0.1", service.port());
      std::vector<double> detect;
      for (int i = 0; i < 20; ++i) {
        if (const auto r = client.Get("/api/tags"); r && r->status == 200)
          detect.push_back(nlohmann::json::parse(r->body).value("detect_ms", 0.0));
        std::this_thread::sleep_for(std::chrono::milliseconds(60));
      }
      std::sort(detect.begin(), detect.end());
      if (!detect.empty()) {
        rows.push_back({room, "tag overlay per frame (median)", detect[detect.size() / 2], "<= 30", "ms"});
        rows.push_back({room, "tag overlay per frame (largest)", detect.back(), "<= 30", "ms"});
      }
      const CaptureRun first = Capture(service, &five);
      const CaptureRun second = Capture(service, &five);
      for (const CaptureRun* c : {&first, &second})
        if (!c->ok) failures.push_back(room + ": " + c->failure);
      rows.push_back(
          {room, "POST to materials.json, first capture", first.seconds, "registration + 1 s", "s"});
      rows.push_back({room, "POST to materials.json, second capture, same pose", second.seconds,
                      room == "room_diffuse" ? "<= 1" : "<= 4", "s"});
      rows.push_back({room, "preview fps while recovering, 5 viewers (lowest)", first.recovering_fps, ">= 5",
                      "frames/s"});
      rows.push_back({room, "recovery worker peak resident set",
                      std::max(first.worker_peak_mib, second.worker_peak_mib), "", "MiB"});
    }
    Load load(service.port(), 20, 5);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const std::vector<uint64_t> before = load.Frames();
    std::this_thread::sleep_for(std::chrono::duration<double>(load_s));
    rows.push_back({room, "preview fps, 20 viewers + 5 pollers (lowest)",
                    MinFps(before, load.Frames(), load_s), "", "frames/s"});
    const CaptureRun loaded = Capture(service, &load);
    if (!loaded.ok) failures.push_back(room + " under load: " + loaded.failure);
    rows.push_back({room, "POST to materials.json under that load", loaded.seconds, "", "s"});
    load.Stop();
    rows.push_back({room, "failed requests under load", double(load.failures()), "0",
                    "of " + std::to_string(load.requests()) + " polls and 20 streams"});
    rows.push_back({room, "service peak resident set", StatusMib(service.pid(), "VmHWM"), "<= 400", "MiB"});
  }
  steps.Done();

  Table table;
  table.notes = {
      "`lumiere serve --source replay:BUNDLE` as a child process; viewers read /api/preview.mjpg, pollers "
      "GET /api/status, /api/tags, /api/captures and /api/snapshot.jpg every 100 ms; a capture is POST "
      "/api/captures {} polled every 10 ms until it ends (the worker's peak: its largest VmRSS seen)",
      "idle " + Fmt(idle_s) + " s, load " + Fmt(load_s) + " s; goals from the issue (docs/appliance.md)"};
  table.columns = {"room", "metric", "value", "unit", "goal"};
  nlohmann::json summary = {{"rows", nlohmann::json::array()}, {"failures", failures}};
  std::vector<std::string> lines;
  for (const Row& r : rows) {
    table.rows.push_back({r.room, "\"" + r.metric + "\"", Fmt(r.value, "%.4g"), r.unit, r.goal});
    summary["rows"].push_back({{"room", r.room}, {"metric", r.metric}, {"value", r.value}, {"unit", r.unit}});
    lines.push_back("serve " + r.room + ": " + r.metric + " " + Fmt(r.value, "%.3g") + " " + r.unit +
                    (r.goal.empty() ? "" : " (goal " + r.goal + ")"));
  }
  for (const std::string& f : failures) lines.push_back("serve: FAILED " + f);
  Section out;
  out.files = {{"serve.csv", table.Text(machine, s.quick)}};
  out.summary = summary;
  out.lines = lines;
  return out;
}

}  // namespace lumiere
