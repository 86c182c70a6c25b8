// lumiere: a thin main (docs/architecture.md): parse, run, one catch.
// Exit codes: 0 success, 1 runtime failure, 2 bad input or bad usage.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "app/commands.h"
#include "capture/frame_source.h"
#include "cli/build_info.h"
#include "cli/exit_codes.h"
#include "cli/flags.h"
#include "cli/signals.h"
#include "core/base/error.h"
#include "core/base/notice.h"

namespace {

bool Interrupted() { return lumiere::SignalReceived() != 0; }

void PrintVersion() {
  std::cout << "lumiere " << lumiere::Version() << "\n";
  for (const auto& [library, version] : lumiere::BuildLibraries())
    std::cout << "  " << library << " " << version << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lumiere: what every surface of a modelled room is made of, from one photo"};
  app.require_subcommand(0, 1);
  bool version = false;
  app.add_flag("--version", version, "Print the version and the libraries lumiere was built with");

  std::vector<std::pair<CLI::App*, lumiere::CommandRun>> commands;
  commands.emplace_back(nullptr, lumiere::AddInfoCommand(app));
  commands.emplace_back(nullptr, lumiere::AddDetectCommand(app, Interrupted));
  commands.emplace_back(nullptr, lumiere::AddRegisterCommand(app));
  commands.emplace_back(nullptr, lumiere::AddCalibrateCommand(app, Interrupted));
  commands.emplace_back(nullptr, lumiere::AddRecoverCommand(app, Interrupted));
  commands.emplace_back(nullptr, lumiere::AddRenderCommand(app, Interrupted));
  commands.emplace_back(nullptr, lumiere::AddExportCommand(app));
  commands.emplace_back(nullptr, lumiere::AddResponseCommand(app));
  commands.emplace_back(nullptr, lumiere::AddFlatFieldCommand(app));
  commands.emplace_back(nullptr, lumiere::AddCaptureCommand(app, Interrupted));
  commands.emplace_back(nullptr, lumiere::AddDevicesCommand(app));
  commands.emplace_back(nullptr, lumiere::AddBenchCommand(app));
  commands.emplace_back(nullptr, lumiere::AddServeCommand(app));
  lumiere::RefuseNonFiniteNumbers(&app);
  const auto subcommands = app.get_subcommands({});
  for (size_t i = 0; i < commands.size(); ++i) commands[i].first = subcommands[i];

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  // Ctrl-C and SIGTERM stop long work at its next progress report; staged
  // outputs are then removed, so nothing is left half-written (cli/signals.h).
  lumiere::InstallSignalHandlers();
  // Notices (a dead run's staging removed) as "note:" lines, unless --quiet.
  bool quiet = false;
  for (auto& [command, run] : commands)
    if (const CLI::Option* q = command->parsed() ? command->get_option_no_throw("--quiet") : nullptr)
      quiet = quiet || q->count() > 0;
  if (!quiet) lumiere::SetNoticeSink([](const std::string& line) { std::cerr << "note: " << line << "\n"; });
  return lumiere::RunWithExitCodes(
      [&] {
        if (version) {
          PrintVersion();
          return 0;
        }
        for (auto& [command, run] : commands)
          if (command->parsed()) return run();
        std::cout << app.help();
        return 0;
      },
      lumiere::SignalReceived);
}
