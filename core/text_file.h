// Whole-file reads and atomic writes (write to a temporary file beside the
// target, then rename, so a reader never sees a half-written file).
#pragma once

#include <filesystem>
#include <string>

namespace lumiere {

// Reads a file; a missing or unreadable one is an InputError naming
// `shown_name` (the path as the user knows it, e.g. "BUNDLE/tags.json").
std::string ReadTextFile(const std::filesystem::path& path, const std::string& shown_name);

// Writes `contents` to `path` atomically. Throws std::runtime_error on failure.
void WriteFileAtomic(const std::filesystem::path& path, const std::string& contents);

}  // namespace lumiere
