// The service's captures: one at a time owns the camera. A job captures in
// process (the preview lets go of the camera meanwhile), then recovers in a
// child process (service/worker.h), and keeps its record (service/store.h)
// up to date: its state, stage and progress, the notes and warnings, the
// result or the error. Clients follow it by polling or by a change counter.
#pragma once
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "service/preview.h"
#include "service/store.h"
#include "service/worker.h"

namespace lumiere {

struct JobSettings {
  std::string source;                   // --source, as capture/devices.h reads it
  int width = 640;                      // what a camera is asked for
  std::filesystem::path executable;     // this program, started as the recovery worker
  uint64_t keep_free = 0;               // bytes the data folder's file system keeps free
  double max_memory_gib = 4;            // the recovery's limit (pipeline/recover.h)
  std::chrono::seconds kill_after{10};  // a cancelled worker still running then is killed
};

// What a client asks of a capture (POST /api/captures), every field optional.
struct CaptureRequest {
  std::optional<int> frames;  // per exposure; default: 1 from a camera, all from a replay
  std::optional<double> exposure_us, gain;
  std::vector<double> bracket;  // stops around exposure_us
  double budget = 0;            // seconds for the recovery; 0: the defaults
  nlohmann::json AsJson() const;
};
// Reads a request body: an InputError naming the field and what it expects
// for anything else (an unknown field among them).
CaptureRequest ParseCaptureRequest(const std::string& body);

// A capture is running already.
class Busy : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Jobs {
 public:
  Jobs(Store& store, Preview& preview, JobSettings settings);
  ~Jobs();
  Jobs(const Jobs&) = delete;
  Jobs& operator=(const Jobs&) = delete;

  // Starts a capture of the newest scene and returns its id. Throws Busy,
  // and std::runtime_error when the disk cannot be freed (Store::EnsureFree)
  // or there is no scene.
  std::string Submit(const CaptureRequest& request);
  // Asks the running job to stop; false when `id` is not the running job.
  bool Cancel(const std::string& id);
  std::optional<std::string> Running() const;
  // The record: the live one for the running job, else the stored one.
  std::optional<nlohmann::json> Status(const std::string& id) const;
  // A count of every change of any job, once it passes `seen` (or after
  // `timeout`): ~0 as `seen` gives the count at once.
  uint64_t WaitChange(uint64_t seen, std::chrono::milliseconds timeout) const;
  // Cancels the running job and waits for it to end (SIGTERM of the service).
  void Shutdown();
  // Starts the recovery worker ahead of the first job (service/worker.h), or
  // again after one ended; call before the first Submit.
  void Warm();

 private:
  void Run(nlohmann::json record, CaptureRequest request);
  void Capture(nlohmann::json& record, const CaptureRequest& request);
  void Recover(nlohmann::json& record, const CaptureRequest& request);
  // The recovery worker, started (again) when there is none or it has ended.
  WorkerProcess& Worker();
  // Sets fields of the running job's record (and writes it when `persist`).
  void Update(nlohmann::json& record, bool persist);

  Store& store_;
  Preview& preview_;
  JobSettings settings_;
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  uint64_t version_ = 0;
  std::optional<nlohmann::json> live_;  // the running job's record
  std::atomic<bool> cancel_{false};
  std::atomic<bool> shutting_down_{false};
  std::thread thread_;
  std::unique_ptr<WorkerProcess> worker_;  // the job thread's (and Warm's before any job)
};

}  // namespace lumiere
