// `lumiere serve ...`: the service is its own executable, lumiere-serve
// beside this one (service/main.cpp), so that the command line carries none
// of its libraries (HTTP, TLS, zip, JPEG); this command runs it with the same
// arguments (`lumiere serve --help` is its help).
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "app/commands.h"

namespace lumiere {

CommandRun AddServeCommand(CLI::App& app) {
  CLI::App* command = app.add_subcommand(
      "serve",
      "The appliance: a web page and HTTP API with a live preview, captures and their results "
      "(docs/appliance.md); `lumiere serve --help` for its options");
  command->prefix_command();
  command->set_help_flag();
  return [command]() -> int {
    const std::filesystem::path service =
        std::filesystem::read_symlink("/proc/self/exe").parent_path() / "lumiere-serve";
    std::vector<std::string> args = {service.string()};
    for (const std::string& a : command->remaining()) args.push_back(a);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(service.c_str(), argv.data());
    throw std::runtime_error("cannot run " + service.string() + ": " + std::strerror(errno) +
                             " (lumiere serve needs lumiere-serve beside lumiere)");
  };
}

}  // namespace lumiere
