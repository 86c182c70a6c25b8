#include "service/worker.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <iostream>
#include <mutex>

#include "calib/tag_detector.h"
#include "core/base/error.h"
#include "core/base/json_field.h"
#include "core/io/image_io.h"
#include "pipeline/recover.h"

extern char** environ;

namespace lumiere {
namespace {

// Requests are a few hundred bytes; a longer line is not the service's.
constexpr size_t kMaxRequestBytes = 64 * 1024;

std::mutex g_out;

void Emit(const nlohmann::json& event) {
  std::lock_guard lock(g_out);
  std::cout << ToJsonText(event, -1) << "\n" << std::flush;
}

// Progress as events, a stage's fraction at most every 0.2 s. Stopping is
// the pipeline's CancellableProgress's to ask (Recover's CancelToken).
class EventSink final : public ProgressSink {
 public:
  Progress Stage(const std::string& stage) override {
    auto last = std::make_shared<std::chrono::steady_clock::time_point>();
    return [stage, last](double fraction) {
      const auto now = std::chrono::steady_clock::now();
      if (now - *last > std::chrono::milliseconds(200) || fraction >= 1) {
        *last = now;
        Emit({{"event", "stage"}, {"stage", stage}, {"fraction", fraction}});
      }
      return true;
    };
  }
  bool Count(const std::string& stage, size_t done, size_t total) override {
    Emit({{"event", "stage"}, {"stage", stage}, {"fraction", total ? double(done) / double(total) : 0.0}});
    return true;
  }
  void Begin(const std::string& stage) override {
    Emit({{"event", "stage"}, {"stage", stage}, {"fraction", 0}});
  }
  void Done() override {}
  void Note(const std::string& line) override { Emit({{"event", "note"}, {"line", line}}); }
  void Warn(const Warning& warning) override { Emit({{"event", "warning"}, {"line", warning.ToString()}}); }
};

RecoverRequest ParseRequest(const std::string& text) {
  const nlohmann::json doc = ParseJson(text, "the worker's request");
  const JsonField root(doc, "the worker's request");
  RecoverRequest request;
  request.bundle = root["bundle"].String();
  request.out = root["out"].String();
  if (auto budget = root.Optional("budget")) request.budget = budget->Number();
  if (auto memory = root.Optional("max_memory_gib")) request.max_memory_gib = memory->PositiveNumber();
  if (auto registration = root.Optional("registration")) request.registration = registration->String();
  return request;
}

}  // namespace

namespace {

// One job: its events, its stderr into the request's log.
void RunJob(const std::string& line, const std::function<bool()>& interrupted, RecoverCache* cache) {
  const nlohmann::json doc = ParseJson(line, "the worker's request");
  if (doc.contains("log") && doc["log"].is_string()) {
    const int fd =
        ::open(doc["log"].get<std::string>().c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd >= 0) {
      ::dup2(fd, STDERR_FILENO);
      ::close(fd);
    }
  }
  EventSink sink;
  RecoverRequest request = ParseRequest(line);
  request.cache = cache;
  const RecoverResult result = Recover(request, sink, CancelToken(interrupted));
  nlohmann::json objects = nlohmann::json::array(), stages = nlohmann::json::array();
  for (const ObjectVerdict& o : result.objects)
    objects.push_back({{"name", o.name},
                       {"model", std::string(ModelName(o.model))},
                       {"reliable", o.reliable},
                       {"why", o.why}});
  for (const ReportStage& s : result.stages) stages.push_back({{"stage", s.key}, {"seconds", s.seconds}});
  Emit(
      {{"event", "result"},
       {"objects", objects},
       {"stages", stages},
       {"reused", {{"forward_geometry", result.reused_geometry}, {"pixel_geometry", result.reused_pixels}}}});
}

}  // namespace

int RunRecoverWorker(const std::function<bool()>& interrupted) {
  // The service gone (killed), its worker stops too: SIGTERM, so that a job
  // running stops at its next progress report with nothing committed.
  // (A service that died before this line closed the worker's stdin: the
  // loop below ends at once. Its parent's pid says nothing: the service may
  // be pid 1 itself, in a container.)
  ::prctl(PR_SET_PDEATHSIG, SIGTERM);
  // Warm before the first job: the codecs that the outputs' pictures need;
  // and kept between jobs: the tag detectors' decode tables.
  LoadImageCodecs();
  KeepTagDetectors(true);
  Emit({{"event", "ready"}});
  RecoverCache cache;  // warm between jobs (pipeline/recover.h)
  std::string line;
  while (std::getline(std::cin, line)) {
    if (line.size() > kMaxRequestBytes) {
      Emit({{"event", "error"}, {"kind", "input"}, {"message", "the worker's request: over 64 KiB"}});
      continue;
    }
    try {
      RunJob(line, interrupted, &cache);
    } catch (const Cancelled& e) {
      Emit({{"event", "error"}, {"kind", "cancelled"}, {"message", e.what()}});
      throw;  // the signal stays set: this worker is done
    } catch (const InputError& e) {
      Emit({{"event", "error"}, {"kind", "input"}, {"message", e.what()}});
    } catch (const std::exception& e) {
      Emit({{"event", "error"}, {"kind", "runtime"}, {"message", e.what()}});
    }
    if (interrupted()) throw Cancelled();
  }
  return 0;
}

WorkerProcess::WorkerProcess(const std::filesystem::path& executable, const std::filesystem::path& log) {
  int in[2], out[2];
  if (::pipe2(in, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  if (::pipe2(out, O_CLOEXEC) != 0) {
    ::close(in[0]);
    ::close(in[1]);
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, in[0], STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  // Nothing else of the service's (its clients' sockets have no close-on-exec).
  posix_spawn_file_actions_addclosefrom_np(&actions, 3);
  const std::string exe = executable.string();
  std::string argument = kWorkerArgument;
  char* argv[] = {const_cast<char*>(exe.c_str()), argument.data(), nullptr};
  const int spawned = posix_spawn(&pid_, exe.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(in[0]);
  ::close(out[1]);
  if (spawned != 0) {
    ::close(in[1]);
    ::close(out[0]);
    throw std::runtime_error("cannot start the recovery process " + exe + ": " + std::strerror(spawned));
  }
  in_fd_ = in[1];
  out_fd_ = out[0];
}

bool WorkerProcess::Send(const nlohmann::json& request) {
  if (ended_ || in_fd_ < 0) return false;
  const std::string text = ToJsonText(request, -1) + "\n";
  // A pipe holds 64 KiB and a request is far smaller: one write, no wait. A
  // worker gone makes it fail with EPIPE (SIGPIPE is ignored by the service).
  return ::write(in_fd_, text.data(), text.size()) == ssize_t(text.size());
}

WorkerProcess::~WorkerProcess() {
  if (in_fd_ >= 0) ::close(in_fd_);  // the end of stdin: an idle worker exits
  if (!reaped_ && pid_ > 0) {
    Kill();
    std::string how;
    Wait(&how);
  }
  if (out_fd_ >= 0) ::close(out_fd_);
}

std::optional<nlohmann::json> WorkerProcess::NextEvent(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const size_t newline = pending_.find('\n');
    if (newline != std::string::npos) {
      const std::string line = pending_.substr(0, newline);
      pending_.erase(0, newline + 1);
      try {
        return nlohmann::json::parse(line);
      } catch (const nlohmann::json::exception&) {
        continue;  // not an event (a library printing on stdout): skipped
      }
    }
    if (ended_) return std::nullopt;
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return std::nullopt;
    pollfd p{out_fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, int(left.count()));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) return std::nullopt;
    char buffer[8192];
    const ssize_t n = ::read(out_fd_, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ended_ = true;
      continue;
    }
    pending_.append(buffer, size_t(n));
    // A line of megabytes is no event of ours: dropped rather than held.
    if (pending_.size() > (1u << 20) && pending_.find('\n') == std::string::npos) pending_.clear();
  }
}

void WorkerProcess::Terminate() {
  if (!reaped_ && pid_ > 0) ::kill(pid_, SIGTERM);
}

void WorkerProcess::Kill() {
  if (!reaped_ && pid_ > 0) ::kill(pid_, SIGKILL);
}

int WorkerProcess::Wait(std::string* how) {
  if (!reaped_) {
    while (::waitpid(pid_, &status_, 0) < 0 && errno == EINTR) {
    }
    reaped_ = true;
  }
  if (WIFSIGNALED(status_)) {
    *how =
        "killed by signal " + std::to_string(WTERMSIG(status_)) + " (" + strsignal(WTERMSIG(status_)) + ")";
    return -WTERMSIG(status_);
  }
  *how = "exited " + std::to_string(WEXITSTATUS(status_));
  return WEXITSTATUS(status_);
}

}  // namespace lumiere
