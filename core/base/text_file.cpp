#include "core/base/text_file.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <system_error>

#include "core/base/error.h"
#include "core/base/interrupt.h"
#include "core/base/notice.h"
#include "core/base/output_folder.h"

namespace lumiere {

std::vector<std::string> FilesUnder(const std::filesystem::path& folder) {
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(folder))
    if (entry.is_regular_file() && entry.path().filename() != kOutputMarker)
      files.push_back((folder / entry.path().lexically_relative(folder)).string());
  std::sort(files.begin(), files.end());
  return files;
}

void CheckRegularFile(const std::filesystem::path& path, const std::string& shown_name) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw InputError(shown_name, "", "file not found");
  if (std::filesystem::is_regular_file(status)) return;
  const char* kind = std::filesystem::is_directory(status) ? "a folder"
                     : std::filesystem::is_fifo(status)    ? "a FIFO (named pipe)"
                     : std::filesystem::is_socket(status)  ? "a socket"
                                                           : "a device or other special file";
  throw InputError(shown_name, "", std::string("expected a regular file, found ") + kind);
}

std::string ReadTextFile(const std::filesystem::path& path, const std::string& shown_name) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(shown_name, "", "file not found");
  if (std::filesystem::is_directory(path, ec))
    throw InputError(shown_name, "", "expected a file, found a folder");
  CheckRegularFile(path, shown_name);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(shown_name, "", std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError(shown_name, "", "read error");
  return buffer.str();
}

namespace {

// What this process has staged and not yet committed or removed
// (RemoveStagedOutputs): paths, each removed as a whole, each with the
// staging folder it locks (a lock; empty for the others).
// Never destroyed: the signal watchdog may read them while the process's
// statics are being destroyed.
std::mutex& StagedMutex() {
  static std::mutex* mutex = new std::mutex;
  return *mutex;
}
std::map<std::string, std::string>& Staged() {
  static std::map<std::string, std::string>* staged = new std::map<std::string, std::string>;
  return *staged;
}
void Stage(const std::filesystem::path& path, bool staged, const std::filesystem::path& locks = {}) {
  const std::lock_guard<std::mutex> lock(StagedMutex());
  if (staged)
    Staged()[path.string()] = locks.string();
  else
    Staged().erase(path.string());
}

void AppendUtf8(char32_t c, std::string* out) {
  if (c < 0x80) {
    out->push_back(char(c));
  } else if (c < 0x800) {
    out->push_back(char(0xC0 | (c >> 6)));
    out->push_back(char(0x80 | (c & 0x3F)));
  } else if (c < 0x10000) {
    out->push_back(char(0xE0 | (c >> 12)));
    out->push_back(char(0x80 | ((c >> 6) & 0x3F)));
    out->push_back(char(0x80 | (c & 0x3F)));
  } else {
    out->push_back(char(0xF0 | (c >> 18)));
    out->push_back(char(0x80 | ((c >> 12) & 0x3F)));
    out->push_back(char(0x80 | ((c >> 6) & 0x3F)));
    out->push_back(char(0x80 | (c & 0x3F)));
  }
}

std::string Utf16ToUtf8(const std::string& bytes, bool big_endian, const std::string& shown_name) {
  if (bytes.size() % 2 != 0)
    throw InputError(shown_name, "",
                     "UTF-16 text of an odd number of bytes (" + std::to_string(bytes.size()) +
                         "): the file is cut short or not UTF-16");
  auto unit = [&](size_t i) {
    const unsigned char a = bytes[i], b = bytes[i + 1];
    return char16_t(big_endian ? (a << 8 | b) : (b << 8 | a));
  };
  auto bad = [&](size_t i) {
    return InputError(shown_name, "byte " + std::to_string(i),
                      "an unpaired UTF-16 surrogate: not valid UTF-16");
  };
  std::string out;
  out.reserve(bytes.size() / 2);
  for (size_t i = 2; i < bytes.size(); i += 2) {  // after the byte-order mark
    const char16_t u = unit(i);
    if (u >= 0xDC00 && u <= 0xDFFF) throw bad(i);
    if (u < 0xD800 || u > 0xDBFF) {
      AppendUtf8(u, &out);
      continue;
    }
    if (i + 2 >= bytes.size()) throw bad(i);
    const char16_t low = unit(i + 2);
    if (low < 0xDC00 || low > 0xDFFF) throw bad(i);
    AppendUtf8(0x10000 + ((char32_t(u) - 0xD800) << 10) + (low - 0xDC00), &out);
    i += 2;
  }
  return out;
}

}  // namespace

std::string AsUtf8(std::string bytes, const std::string& shown_name, std::string* encoding) {
  auto starts = [&](const char* mark, size_t n) {
    return bytes.size() >= n && bytes.compare(0, n, mark, n) == 0;
  };
  if (starts("\xEF\xBB\xBF", 3)) return bytes.substr(3);
  const bool little = starts("\xFF\xFE", 2), big = starts("\xFE\xFF", 2);
  if (!little && !big) return bytes;
  if (encoding) *encoding = big ? "UTF-16BE" : "UTF-16LE";
  return Utf16ToUtf8(bytes, big, shown_name);
}

void WriteFileAtomic(const std::filesystem::path& path, const std::string& contents) {
  ThrowIfInterrupted();
  const std::filesystem::path temporary = path.string() + ".tmp." + std::to_string(::getpid());
  const StagedPath staged(temporary);
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(errno));
    errno = 0;
    out << contents;
    out.flush();
    if (!out) {
      // The stream keeps no reason; the failed write left it in errno (ENOSPC: a full disk).
      const std::string why = errno ? std::strerror(errno) : "an error of the stream";
      std::filesystem::remove(temporary);
      throw std::runtime_error("cannot write " + path.string() + ": " + why);
    }
  }
  if (Interrupted()) {  // not renamed into place after a SIGINT or SIGTERM: an output is whole or absent
    std::filesystem::remove(temporary);
    throw Cancelled();
  }
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) {
    std::filesystem::remove(temporary);
    throw std::runtime_error("cannot rename " + temporary.string() + " to " + path.string() + ": " +
                             ec.message());
  }
}

namespace {

// Whether `fd` (locked) is still the file at `path`: another run may have
// removed a dead run's lock file, and made a new one, between our open and
// our flock.
bool SameFile(int fd, const std::filesystem::path& path) {
  struct stat held {
  }, named{};
  return ::fstat(fd, &held) == 0 && ::stat(path.c_str(), &named) == 0 && held.st_dev == named.st_dev &&
         held.st_ino == named.st_ino;
}

// Removes the staging folders of dead runs beside `final_path`: those whose
// lock file no live process holds. A dead run's earlier output (STAGING.old,
// when it died between Commit's two renames) goes back to `final_path` if
// nothing took its place, else it is removed.
std::vector<std::filesystem::path> RemoveStale(const std::filesystem::path& parent, const std::string& prefix,
                                               const std::filesystem::path& final_path) {
  std::vector<std::filesystem::path> removed;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(parent, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0 || name.size() < 5 || name.compare(name.size() - 5, 5, ".lock") != 0)
      continue;
    const int fd = ::open(entry.path().c_str(), O_RDWR | O_CLOEXEC | O_NOFOLLOW);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0 && SameFile(fd, entry.path())) {
      const std::filesystem::path staging = parent / name.substr(0, name.size() - 5);
      const std::filesystem::path old = staging.string() + ".old";
      if (std::filesystem::exists(old, ec) && !std::filesystem::exists(final_path, ec))
        std::filesystem::rename(old, final_path, ec);
      std::filesystem::remove_all(old, ec);
      std::filesystem::remove_all(staging, ec);
      std::filesystem::remove(entry.path(), ec);
      removed.push_back(staging);
    }
    ::close(fd);
  }
  return removed;
}

}  // namespace

StagedPath::StagedPath(std::filesystem::path path) : path_(std::move(path)) { Stage(path_, true); }
StagedPath::~StagedPath() { Stage(path_, false); }

void RemoveStagedOutputs() {
  const std::lock_guard<std::mutex> lock(StagedMutex());
  // Folders and files first; a staging folder's lock only once the folder is
  // gone (a lock without its folder would hide a leftover from the next run).
  std::error_code ec;
  for (const auto& [path, locked] : Staged())
    if (locked.empty()) std::filesystem::remove_all(path, ec);
  for (const auto& [path, locked] : Staged())
    if (!locked.empty() && !std::filesystem::exists(locked, ec)) std::filesystem::remove(path, ec);
  Staged().clear();
}

StagedDir::StagedDir(const std::filesystem::path& final_path, const std::string& kind)
    : final_(final_path.lexically_normal()) {
  if (!final_.has_filename() && final_.has_parent_path()) final_ = final_.parent_path();  // "out/"
  std::filesystem::path parent = final_.parent_path();
  if (parent.empty()) parent = ".";
  std::filesystem::create_directories(parent);
  std::string prefix = ".";  // (appended, not "." + name: GCC 12 warns falsely of an overlap there)
  prefix.append(final_.filename().string()).append(".partial-");
  stale_removed_ = RemoveStale(parent, prefix, final_);
  for (const std::filesystem::path& stale : stale_removed_)
    Notice("removed " + stale.string() + ", the staging folder of a run that did not finish");
  staging_ = parent / (prefix + std::to_string(::getpid()));
  lock_path_ = staging_.string() + ".lock";
  // The lock: made and locked, and still the file of that name once locked
  // (else a cleaning run took it for a dead one's in between: again).
  for (int attempt = 0; attempt < 8 && lock_fd_ < 0; ++attempt) {
    const int fd = ::open(lock_path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0) break;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0 && SameFile(fd, lock_path_))
      lock_fd_ = fd;
    else
      ::close(fd);
  }
  if (lock_fd_ < 0)
    throw std::runtime_error("cannot lock " + lock_path_.string() + ": " + std::strerror(errno));
  Stage(lock_path_, true, staging_);
  Stage(staging_, true);
  try {
    std::error_code ec;
    std::filesystem::remove_all(staging_, ec);
    std::filesystem::create_directories(staging_);
    WriteFileAtomic(staging_ / kOutputMarker, MarkerLine(kind) + "\n");
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove_all(staging_, ec);
    Stage(staging_, false);
    Unlock();
    throw;
  }
}

void StagedDir::Unlock() {
  if (lock_fd_ < 0) return;
  std::error_code ec;
  std::filesystem::remove(lock_path_, ec);
  Stage(lock_path_, false);
  ::close(lock_fd_);
  lock_fd_ = -1;
}

StagedDir::~StagedDir() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove_all(staging_, ec);
    Stage(staging_, false);
  }
  Unlock();
}

void StagedDir::Commit() {
  ThrowIfInterrupted();  // the staging folder is then removed: the output is whole or absent
  std::error_code ec;
  std::filesystem::path old;
  if (std::filesystem::exists(final_, ec)) {
    old = staging_.string() + ".old";
    std::filesystem::rename(final_, old, ec);
    if (ec) throw std::runtime_error("cannot replace " + final_.string() + ": " + ec.message());
  }
  std::filesystem::rename(staging_, final_, ec);
  if (ec) {
    if (!old.empty()) std::filesystem::rename(old, final_, ec);
    throw std::runtime_error("cannot write " + final_.string() + ": " + ec.message());
  }
  committed_ = true;
  Stage(staging_, false);
  if (!old.empty()) std::filesystem::remove_all(old, ec);
  Unlock();
}

}  // namespace lumiere
