#include "service/archive.h"

#include <archive.h>
#include <archive_entry.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <ctime>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "core/base/error.h"

namespace lumiere {
namespace {

struct ReadCloser {
  void operator()(archive* a) const { archive_read_free(a); }
};
struct WriteCloser {
  void operator()(archive* a) const { archive_write_free(a); }
};

void WriteEntryData(archive* in, const std::filesystem::path& file, const std::string& name,
                    uint64_t* unpacked, const ZipLimits& limits, const std::string& zip) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(zip, "entry '" + name + "'", "cannot be created (named twice?)");
  for (;;) {
    const void* block = nullptr;
    size_t size = 0;
    la_int64_t offset = 0;
    const int r = archive_read_data_block(in, &block, &size, &offset);
    if (r == ARCHIVE_EOF) break;
    if (r != ARCHIVE_OK) {
      ::close(fd);
      throw InputError(zip, "entry '" + name + "'", archive_error_string(in));
    }
    *unpacked += size;
    if (*unpacked > limits.max_unpacked_bytes) {
      ::close(fd);
      throw InputError(zip, "",
                       "unpacks to more than " + std::to_string(limits.max_unpacked_bytes >> 20) + " MiB");
    }
    if (::pwrite(fd, block, size, offset) != ssize_t(size)) {
      ::close(fd);
      throw std::runtime_error(file.string() + ": cannot write (is the disk full?)");
    }
  }
  if (::close(fd) != 0) throw std::runtime_error(file.string() + ": cannot write (is the disk full?)");
}

}  // namespace

bool IsSafeRelativePath(const std::string& name) {
  std::string path = name;
  if (!path.empty() && path.back() == '/') path.pop_back();  // a folder entry
  if (path.empty() || path.size() > 255 || path[0] == '/') return false;
  size_t start = 0;
  for (;;) {
    const size_t end = std::min(path.find('/', start), path.size());
    const std::string part = path.substr(start, end - start);
    if (part.empty() || part == "." || part == "..") return false;
    for (unsigned char c : part)
      if (c < 0x20 || c >= 0x7f || c == '\\' || c == ':') return false;
    if (end == path.size()) return true;
    start = end + 1;
  }
}

void ExtractZip(const std::filesystem::path& zip, const std::filesystem::path& dest,
                const ZipLimits& limits) {
  const std::string shown = zip.filename().string();
  std::unique_ptr<archive, ReadCloser> in(archive_read_new());
  archive_read_support_format_zip(in.get());
  if (archive_read_open_filename(in.get(), zip.c_str(), 1 << 16) != ARCHIVE_OK)
    throw InputError(shown, "", std::string("not a zip archive (") + archive_error_string(in.get()) + ")");
  size_t entries = 0;
  uint64_t unpacked = 0;
  archive_entry* entry = nullptr;
  for (;;) {
    const int r = archive_read_next_header(in.get(), &entry);
    if (r == ARCHIVE_EOF) break;
    if (r != ARCHIVE_OK && r != ARCHIVE_WARN)
      throw InputError(shown, "",
                       std::string("a damaged zip archive (") + archive_error_string(in.get()) + ")");
    if (++entries > limits.max_entries)
      throw InputError(shown, "", "more than " + std::to_string(limits.max_entries) + " entries");
    const char* raw = archive_entry_pathname(entry);
    const std::string name = raw ? raw : "";
    if (!IsSafeRelativePath(name))
      throw InputError(shown, "entry '" + name + "'",
                       "not a plain relative name (absolute, '..' or odd characters)");
    const mode_t type = archive_entry_filetype(entry);
    if (archive_entry_hardlink(entry) || archive_entry_symlink(entry) ||
        (type != AE_IFREG && type != AE_IFDIR))
      throw InputError(shown, "entry '" + name + "'",
                       "a link or special file; only files and folders are taken");
    const std::filesystem::path target = dest / name;
    std::error_code error;
    // A name that is a file's and a folder's too ("a", then "a/b" or "a/").
    if (!std::filesystem::create_directories(type == AE_IFDIR ? target : target.parent_path(), error) &&
        error)
      throw InputError(shown, "entry '" + name + "'",
                       "its folder cannot be made (a file of that name came first?): " + error.message());
    if (type == AE_IFDIR) continue;
    if (std::filesystem::is_symlink(target.parent_path()))
      throw InputError(shown, "entry '" + name + "'", "its folder is a link");
    WriteEntryData(in.get(), target, name, &unpacked, limits, shown);
  }
}

void WriteZip(const std::vector<std::pair<std::string, std::filesystem::path>>& files,
              const std::filesystem::path& out) {
  const std::filesystem::path temporary = out.string() + ".partial";
  {
    std::unique_ptr<archive, WriteCloser> zip(archive_write_new());
    archive_write_set_format_zip(zip.get());
    if (archive_write_open_filename(zip.get(), temporary.c_str()) != ARCHIVE_OK)
      throw std::runtime_error(temporary.string() + ": " + archive_error_string(zip.get()));
    for (const auto& [name, file] : files) {
      std::ifstream in(file, std::ios::binary);
      const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      if (!in.good() && !in.eof()) throw std::runtime_error(file.string() + ": cannot read");
      std::unique_ptr<archive_entry, void (*)(archive_entry*)> e(archive_entry_new(), archive_entry_free);
      archive_entry_set_pathname(e.get(), name.c_str());
      archive_entry_set_size(e.get(), la_int64_t(data.size()));
      archive_entry_set_filetype(e.get(), AE_IFREG);
      archive_entry_set_perm(e.get(), 0644);
      archive_entry_set_mtime(e.get(), std::time(nullptr), 0);
      if (archive_write_header(zip.get(), e.get()) != ARCHIVE_OK ||
          archive_write_data(zip.get(), data.data(), data.size()) != la_ssize_t(data.size()))
        throw std::runtime_error(temporary.string() + ": " + archive_error_string(zip.get()));
    }
    if (archive_write_close(zip.get()) != ARCHIVE_OK)
      throw std::runtime_error(temporary.string() + ": " + archive_error_string(zip.get()));
  }
  std::filesystem::rename(temporary, out);
}

}  // namespace lumiere
