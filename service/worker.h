// Recovery in a child process, so that a crash, a runaway allocation or a
// stuck library call in one job never takes the service down. The child is
// this executable started with kWorkerArgument (not a command: no --help
// lists it). It stays up between jobs, warm (the image codecs loaded, its
// pages mapped): it reads one request per line on stdin, calls the
// pipeline's Recover in process, and writes events as JSON lines on stdout:
//   {"event": "ready"}                                   once, when it has started
//   {"event": "stage", "stage": "form factors", "fraction": 0.4}
//   {"event": "note" | "warning", "line": "..."}
//   {"event": "result", "objects": [{"name", "model", "reliable", "why"}], "stages": [...]}
//   {"event": "error", "kind": "input" | "runtime" | "cancelled", "message": "..."}
// A job ends with its result or its error. SIGTERM stops the job at its next
// progress report, with nothing written, and then the worker (the signal
// stays set); the end of stdin ends it too.
#pragma once
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace lumiere {

inline constexpr const char* kWorkerArgument = "__recover-worker";

// The child's side. A request: {"bundle", "out", "log", "budget",
// "max_memory_gib", "registration"}; its stderr goes to "log" while it runs.
// Returns the exit code (0 at the end of stdin); a cancelled job's
// Cancelled is rethrown, for RunWithExitCodes, after its event.
int RunRecoverWorker(const std::function<bool()>& interrupted);

// The service's side.
class WorkerProcess {
 public:
  // Starts `executable` kWorkerArgument, its stderr into `log` until a job
  // names its own. Throws std::runtime_error when it cannot.
  WorkerProcess(const std::filesystem::path& executable, const std::filesystem::path& log);
  ~WorkerProcess();  // closes stdin, then kills and reaps a child still running
  WorkerProcess(const WorkerProcess&) = delete;
  WorkerProcess& operator=(const WorkerProcess&) = delete;

  // Sends a job. False when the worker has gone.
  bool Send(const nlohmann::json& request);
  // The next event, waiting up to `timeout`; nullopt on timeout and at the
  // end of the output (then ended() is true: the worker has gone).
  std::optional<nlohmann::json> NextEvent(std::chrono::milliseconds timeout);
  bool ended() const { return ended_; }
  void Terminate();  // SIGTERM: the child stops at its next progress report
  void Kill();       // SIGKILL
  // Waits for the child; its status as "exited N" / "killed by signal N",
  // and the exit code (-signal when killed).
  int Wait(std::string* how);
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int in_fd_ = -1, out_fd_ = -1;
  bool ended_ = false, reaped_ = false;
  int status_ = 0;
  std::string pending_;
};

}  // namespace lumiere
