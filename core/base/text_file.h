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

// Writes `contents` to `path` atomically. Throws std::runtime_error on failure.
void WriteFileAtomic(const std::filesystem::path& path, const std::string& contents);

// The regular files under `folder` (recursively, sorted), each as
// `folder`/NAME: what a file-writing command reports as "written".
std::vector<std::string> FilesUnder(const std::filesystem::path& folder);

// An output folder written as a whole: everything goes into a staging folder
// beside it (".NAME.partial-PID"), and Commit() puts it in place in one
// rename (an earlier folder of that name is replaced). Destroyed without a
// Commit(), it removes the staging folder: an interrupted or failed command
// leaves no half-written output.
class StagedDir {
 public:
  explicit StagedDir(const std::filesystem::path& final_path);
  ~StagedDir();
  StagedDir(const StagedDir&) = delete;
  StagedDir& operator=(const StagedDir&) = delete;

  const std::filesystem::path& path() const { return staging_; }
  void Commit();

 private:
  std::filesystem::path final_, staging_;
  bool committed_ = false;
};

}  // namespace lumiere
