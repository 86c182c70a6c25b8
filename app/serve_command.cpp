// `lumiere serve ...`: the service is its own executable, lumiere-serve
// beside this one (service/main.cpp), so that the command line carries none
// of its libraries (HTTP, TLS, zip, JPEG); this command runs it with the same
// arguments (`lumiere serve --help` is its help).
#include "app/commands.h"
#include "app/exec_beside.h"

namespace lumiere {

CommandRun AddServeCommand(CLI::App& app) {
  CLI::App* command = app.add_subcommand(
      "serve",
      "The appliance: a web page and HTTP API with a live preview, captures and their results "
      "(docs/appliance.md); `lumiere serve --help` for its options");
  command->prefix_command();
  command->set_help_flag();
  return [command]() -> int { ExecBeside("lumiere-serve", command->remaining(), "lumiere serve"); };
}

}  // namespace lumiere
