// `lumiere bench ...`: the benchmark suite (bench/suite.cpp) is its own
// executable, lumiere-bench beside this one, so the device binary carries
// none of it (no Blender runs, no OpenCV for the charts); this command runs
// it with the same arguments (`lumiere bench --help` is its help).
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "app/commands.h"

namespace lumiere {

CommandRun AddBenchCommand(CLI::App& app) {
  CLI::App* command = app.add_subcommand(
      "bench",
      "Speed against accuracy on this machine: CSV tables and log-log SVG charts (docs/benchmarks.md); "
      "`lumiere bench --help` for its options");
  command->prefix_command();
  command->set_help_flag();
  return [command]() -> int {
    const std::filesystem::path suite =
        std::filesystem::read_symlink("/proc/self/exe").parent_path() / "lumiere-bench";
    std::vector<std::string> args = {suite.string()};
    for (const std::string& a : command->remaining()) args.push_back(a);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(suite.c_str(), argv.data());
    throw std::runtime_error("cannot run " + suite.string() + ": " + std::strerror(errno) +
                             " (lumiere bench needs lumiere-bench beside lumiere)");
  };
}

}  // namespace lumiere
