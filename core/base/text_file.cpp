#include "core/base/text_file.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include "core/base/error.h"

namespace lumiere {

std::vector<std::string> FilesUnder(const std::filesystem::path& folder) {
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(folder))
    if (entry.is_regular_file()) files.push_back((folder / entry.path().lexically_relative(folder)).string());
  std::sort(files.begin(), files.end());
  return files;
}

std::string ReadTextFile(const std::filesystem::path& path, const std::string& shown_name) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(shown_name, "", "file not found");
  if (std::filesystem::is_directory(path, ec))
    throw InputError(shown_name, "", "expected a file, found a folder");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(shown_name, "", std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError(shown_name, "", "read error");
  return buffer.str();
}

void WriteFileAtomic(const std::filesystem::path& path, const std::string& contents) {
  const std::filesystem::path temporary = path.string() + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + temporary.string() + ": " + std::strerror(errno));
    out << contents;
    out.flush();
    if (!out) {
      std::filesystem::remove(temporary);
      throw std::runtime_error("write failed: " + temporary.string());
    }
  }
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) {
    std::filesystem::remove(temporary);
    throw std::runtime_error("cannot rename " + temporary.string() + " to " + path.string() + ": " +
                             ec.message());
  }
}

StagedDir::StagedDir(const std::filesystem::path& final_path) : final_(final_path) {
  std::filesystem::path parent = final_.parent_path();
  if (parent.empty()) parent = ".";
  std::filesystem::create_directories(parent);
  std::string name = ".";
  name.append(final_.filename().string()).append(".partial-").append(std::to_string(::getpid()));
  staging_ = parent / name;
  std::error_code ec;
  std::filesystem::remove_all(staging_, ec);
  std::filesystem::create_directories(staging_);
}

StagedDir::~StagedDir() {
  if (committed_) return;
  std::error_code ec;
  std::filesystem::remove_all(staging_, ec);
}

void StagedDir::Commit() {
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
  if (!old.empty()) std::filesystem::remove_all(old, ec);
}

}  // namespace lumiere
