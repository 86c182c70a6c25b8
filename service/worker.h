// Recovery in a child process, so that a crash, a runaway allocation or a
// stuck library call in one job never takes the service down. The child is
// this executable started with kWorkerArgument (not a command: no --help
// lists it); it reads one request as JSON on stdin, calls the pipeline's
// Recover in process, and writes events as JSON lines on stdout:
//   {"event": "stage", "stage": "form factors", "fraction": 0.4}
//   {"event": "note" | "warning", "line": "..."}
//   {"event": "result", "objects": [{"name", "model", "reliable", "why"}], "stages": [...]}
//   {"event": "error", "kind": "input" | "runtime" | "cancelled", "message": "..."}
// SIGTERM stops it at the next progress report (cli/signals.h), with
// nothing written.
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

// The child's side: {"bundle", "out", "budget", "max_memory_gib",
// "registration"} on stdin. Returns the exit code (errors are thrown, for
// RunWithExitCodes, after their event is written).
int RunRecoverWorker(const std::function<bool()>& interrupted);

// The service's side.
class WorkerProcess {
 public:
  // Starts `executable` kWorkerArgument with `request` on its stdin and its
  // stderr appended to `log`. Throws std::runtime_error when it cannot.
  WorkerProcess(const std::filesystem::path& executable, const nlohmann::json& request,
                const std::filesystem::path& log);
  ~WorkerProcess();  // kills and reaps a child still running
  WorkerProcess(const WorkerProcess&) = delete;
  WorkerProcess& operator=(const WorkerProcess&) = delete;

  // The next event, waiting up to `timeout`; nullopt on timeout and at the
  // end of the output (then ended() is true).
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
  int out_fd_ = -1;
  bool ended_ = false, reaped_ = false;
  int status_ = 0;
  std::string pending_;
};

}  // namespace lumiere
