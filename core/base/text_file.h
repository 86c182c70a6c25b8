// Whole-file reads and atomic writes (write to a temporary file beside the
// target, then rename, so a reader never sees a half-written file).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace lumiere {

// Reads a file; a missing or unreadable one is an InputError naming
// `shown_name` (the path as the user knows it, e.g. "BUNDLE/tags.json").
std::string ReadTextFile(const std::filesystem::path& path, const std::string& shown_name);

// Text as exporters write it, as UTF-8: a UTF-8 byte-order mark is dropped,
// UTF-16 with a byte-order mark (either order) converted. `encoding`, where
// given, is set to "UTF-16LE" or "UTF-16BE" for converted text and left
// alone otherwise. Malformed UTF-16 (an odd byte count, an unpaired
// surrogate) is an InputError naming `shown_name` and the byte offset.
std::string AsUtf8(std::string bytes, const std::string& shown_name, std::string* encoding = nullptr);

// An InputError naming `shown_name` unless `path` is a regular file (after
// symbolic links): a FIFO, a device or a socket would block a read, or never
// end, and is never an input.
void CheckRegularFile(const std::filesystem::path& path, const std::string& shown_name);

// Writes `contents` to `path` atomically. Throws std::runtime_error on failure.
void WriteFileAtomic(const std::filesystem::path& path, const std::string& contents);

// Removes every staging folder (and its lock) and temporary file that this
// process has open: for a stop that cannot wait for the cooperative one
// (the signal watchdog, cli/signals.h), just before it ends the process.
void RemoveStagedOutputs();

// A temporary path written for as long as it lives (RemoveStagedOutputs
// removes it while it does).
class StagedPath {
 public:
  explicit StagedPath(std::filesystem::path path);
  ~StagedPath();
  StagedPath(const StagedPath&) = delete;
  StagedPath& operator=(const StagedPath&) = delete;

 private:
  std::filesystem::path path_;
};

// The regular files under `folder` (recursively, sorted), each as
// `folder`/NAME: what a file-writing command reports as "written".
std::vector<std::string> FilesUnder(const std::filesystem::path& folder);

// An output folder written as a whole: everything goes into a staging folder
// beside it (".NAME.partial-PID"), and Commit() puts it in place in one
// rename (an earlier folder of that name is replaced). Destroyed without a
// Commit(), it removes the staging folder: an interrupted or failed command
// leaves no half-written output. The folder holds kOutputMarker
// (core/base/output_folder.h). While it is staged, the run holds a lock on
// ".NAME.partial-PID.lock" beside it; a staging folder whose lock nobody
// holds is a dead run's (killed, or its machine stopped), and is removed
// when the next run stages the same folder (stale_removed() names them).
class StagedDir {
 public:
  // `kind`: what the marker says it holds (core/base/output_folder.h,
  // MarkerLine): "output", or "bundle" for a capture.
  explicit StagedDir(const std::filesystem::path& final_path, const std::string& kind = "output");
  ~StagedDir();
  StagedDir(const StagedDir&) = delete;
  StagedDir& operator=(const StagedDir&) = delete;

  const std::filesystem::path& path() const { return staging_; }
  void Commit();
  const std::vector<std::filesystem::path>& stale_removed() const { return stale_removed_; }

 private:
  void Unlock();

  std::filesystem::path final_, staging_, lock_path_;
  int lock_fd_ = -1;
  bool committed_ = false;
  std::vector<std::filesystem::path> stale_removed_;
};

}  // namespace lumiere
