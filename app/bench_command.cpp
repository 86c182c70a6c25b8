// `lumiere bench ...`: the benchmark suite (bench/suite.cpp) is its own
// executable, lumiere-bench beside this one, so the device binary carries
// none of it (no Blender runs, no OpenCV for the charts); this command runs
// it with the same arguments (`lumiere bench --help` is its help).
#include "app/commands.h"
#include "app/exec_beside.h"

namespace lumiere {

CommandRun AddBenchCommand(CLI::App& app) {
  CLI::App* command = app.add_subcommand(
      "bench",
      "Speed against accuracy on this machine: CSV tables and log-log SVG charts (docs/benchmarks.md); "
      "`lumiere bench --help` for its options");
  command->prefix_command();
  command->set_help_flag();
  return [command]() -> int { ExecBeside("lumiere-bench", command->remaining(), "lumiere bench"); };
}

}  // namespace lumiere
