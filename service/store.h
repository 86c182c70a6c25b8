// What the service keeps under --data: the scene's versions and the
// captures, each a folder with its record (job.json), its bundle and its
// recovery. Every file is written atomically (core/base/text_file.h), every
// folder whole (StagedDir), so after a crash or SIGKILL the list is what was
// committed; a job that was running then reads as interrupted.
//
//   DATA/scenes/N/             scene version N (scene.obj ..., tags.json, camera.json)
//   DATA/captures/ID/job.json  the record: state, stage, progress, error, summary
//   DATA/captures/ID/bundle/   the capture (the bundle spec's form)
//   DATA/captures/ID/out/      the recovery (materials.json, report.html, ...)
//   DATA/captures/ID/export/   exports made on request
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace lumiere {

// A capture's states; the last four are final.
inline constexpr const char* kQueued = "queued";
inline constexpr const char* kCapturing = "capturing";
inline constexpr const char* kRecovering = "recovering";
inline constexpr const char* kDone = "done";
inline constexpr const char* kFailed = "failed";
inline constexpr const char* kCancelled = "cancelled";
inline constexpr const char* kInterrupted = "interrupted";
bool IsFinalState(const std::string& state);

// Whether `id` has the form the service gives (YYYYMMDD-HHMMSS-xxxx): the
// only names a client may use.
bool IsCaptureId(const std::string& id);

class Store {
 public:
  // Creates the folders; marks the records of jobs that were running (the
  // service was stopped or killed) as interrupted, saying so.
  // `free_bytes`: what the file system has free (statvfs of `data` when
  // empty; a test's own count otherwise).
  explicit Store(std::filesystem::path data, std::function<uint64_t()> free_bytes = {});
  const std::filesystem::path& data() const { return data_; }

  std::string NewCaptureId();
  std::filesystem::path CaptureDir(const std::string& id) const;
  // The record, or nullopt when there is no such capture.
  std::optional<nlohmann::json> Record(const std::string& id) const;
  void WriteRecord(const nlohmann::json& record);
  // Every record, newest first.
  std::vector<nlohmann::json> Records() const;
  // Removes a capture (its folder renamed away first: the list never shows
  // half of one). False when there is none.
  bool Remove(const std::string& id);

  // The newest scene version, 0 when there is none.
  int LatestScene() const;
  std::filesystem::path SceneDir(int version) const;
  // `folder` (a checked scene) becomes the next version, moved in whole;
  // returns the version. `same_as_latest`: nothing is added when the files
  // equal the newest version's (the --scene given at every start).
  int AddScene(const std::filesystem::path& folder, bool move, bool same_as_latest = false);

  // Frees space for a capture: while the file system has less than
  // `keep_free` bytes free, removes the oldest finished capture. Returns the
  // ids removed; throws std::runtime_error when it cannot free enough.
  std::vector<std::string> EnsureFree(uint64_t keep_free);
  uint64_t FreeBytes() const;

 private:
  std::filesystem::path data_;
  std::function<uint64_t()> free_bytes_;
  mutable std::mutex mutex_;
};

}  // namespace lumiere
