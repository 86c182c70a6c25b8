#include "app/exec_beside.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace lumiere {

void ExecBeside(const std::string& program, const std::vector<std::string>& args,
                const std::string& command) {
  const std::filesystem::path path = std::filesystem::read_symlink("/proc/self/exe").parent_path() / program;
  std::vector<std::string> all = {path.string()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  ::execv(path.c_str(), argv.data());
  throw std::runtime_error("cannot run " + path.string() + ": " + std::strerror(errno) + " (" + command +
                           " needs " + program + " beside lumiere)");
}

}  // namespace lumiere
