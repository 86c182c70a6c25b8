// Zip archives for the service (libarchive): a scene uploaded as a zip, and
// exports of several files downloaded as one. Extraction trusts nothing in
// the archive: names are checked before anything is written (no absolute
// path, no "..", no backslash, no link, device or FIFO), files are created
// new (never through a symbolic link), and the entry count and unpacked size
// are limited (a zip bomb stops at the limit).
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace lumiere {

struct ZipLimits {
  size_t max_entries = 10000;
  uint64_t max_unpacked_bytes = uint64_t(1) << 30;  // 1 GiB in all
};

// Unpacks `zip` into `dest` (an empty folder). An InputError naming the
// entry and what was wrong with it; `dest` may then hold part of the
// archive, which the caller removes (it stages into a folder of its own).
void ExtractZip(const std::filesystem::path& zip, const std::filesystem::path& dest, const ZipLimits& limits);

// Writes `files` (the name in the archive, the file) as a zip at `out`,
// atomically.
void WriteZip(const std::vector<std::pair<std::string, std::filesystem::path>>& files,
              const std::filesystem::path& out);

// Whether `name` is a safe relative path: components of printable ASCII
// other than "/" and "\", none empty, "." or "..".
bool IsSafeRelativePath(const std::string& name);

}  // namespace lumiere
