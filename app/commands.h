// The commands of `lumiere`: each registers its subcommand and options on the
// CLI11 app and returns the function that runs it (which returns the exit code).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace lumiere {

using CommandRun = std::function<int()>;

CommandRun AddInfoCommand(CLI::App& app);
// `interrupted` says whether Ctrl-C or SIGTERM arrived. Every command takes
// --json and --quiet (cli/output.h, docs/cli.md).
CommandRun AddDetectCommand(CLI::App& app, const std::function<bool()>& interrupted);
CommandRun AddRegisterCommand(CLI::App& app);
CommandRun AddCalibrateCommand(CLI::App& app, const std::function<bool()>& interrupted);
CommandRun AddRecoverCommand(CLI::App& app, const std::function<bool()>& interrupted);
CommandRun AddRenderCommand(CLI::App& app, const std::function<bool()>& interrupted);
CommandRun AddExportCommand(CLI::App& app);
CommandRun AddResponseCommand(CLI::App& app);
CommandRun AddFlatFieldCommand(CLI::App& app);
CommandRun AddCaptureCommand(CLI::App& app, const std::function<bool()>& interrupted);
CommandRun AddDevicesCommand(CLI::App& app);
CommandRun AddBenchCommand(CLI::App& app);
// `lumiere serve`: runs lumiere-serve (service/main.cpp).
CommandRun AddServeCommand(CLI::App& app);

}  // namespace lumiere
