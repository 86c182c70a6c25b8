// `lumiere-bench [--quick] --out DIR` (run as `lumiere bench`): speed against accuracy, measured on
// this machine, as CSV tables and log-log SVG charts (docs/benchmarks.md):
//   form_factors*.csv/.svg  form-factor error vs time per method on Howell's
//                           closed forms (item 1);
//   radiosity.csv/.svg      progressive refinement's error vs time against a
//                           converged Gauss-Seidel solve, Cornell box (item 2);
//   hierarchical.csv        hierarchical radiosity's error vs time over its
//                           epsilon, the same reference (item 2; on radiosity.svg);
//   scaling_*.csv/.svg      time vs pixels and vs elements with the fitted
//                           log-log slope (item 5);
//   detection.csv/.svg      tag detection time vs resolution and decimation
//                           (item 6);
//   forward_vs_cycles.csv/.svg  the forward render's error vs time per
//                           form-factor method and solver setting, beside
//                           Blender Cycles at several sample counts on the
//                           same view, timed in the same run (item 3);
//   recovery_budget.csv/.svg  recovery's accuracy per rung vs the time of
//                           `recover --budget` (item 4).
// Everything is measured before anything is written; each file is then
// written to a temporary name and renamed, so Ctrl-C leaves no partial file.
#include <fcntl.h>
#include <signal.h>

#include "bench/suite/common.h"
#include "cli/exit_codes.h"
#include "cli/signals.h"

#ifndef LUMIERE_SOURCE_DIR
#define LUMIERE_SOURCE_DIR "."
#endif

namespace lumiere {

// Every item of the benchmark list (docs/method.md, section 10) is measured; the JSON keeps the key.
const std::vector<std::string> kNotImplemented = {};

namespace {

int BenchMain(int argc, char** argv, const std::function<bool()>& interrupted) {
  CLI::App app{"lumiere bench: speed against accuracy on this machine (docs/benchmarks.md)", "lumiere bench"};
  struct Options {
    bool quick = false;
    std::string out;
    std::vector<std::string> only;
    std::string fixtures = std::string(LUMIERE_SOURCE_DIR) + "/fixtures";
    OutputFlags output;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = &app;
  command->add_flag("--quick", options->quick, "Fewer settings and shorter timings (well under 2 minutes)");
  command->add_option("--out", options->out, "The folder to write the tables and charts into")->required();
  command->add_option(
      "--only", options->only,
      "Measure only these sections (form_factors, form_factor_rows, radiosity, scaling, detection, "
      "forward_vs_cycles, recovery_budget, tessellation, family, serve)");
  command
      ->add_option("--fixtures", options->fixtures,
                   "The fixtures folder (cornell, room_diffuse); default: the source tree's")
      ->capture_default_str();
  AddOutputFlags(
      command, &options->output,
      "Print the measurements (per section), the machine, what is not implemented, and \"written\"");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  {
    const auto start = Clock::now();
    BenchSettings settings;
    settings.quick = options->quick;
    settings.fixtures = options->fixtures;
    settings.min_seconds = options->quick ? 0.05 : 0.3;
    const Machine machine = Machine::This();
    Steps steps(options->output.quiet, interrupted, options->output.json);
    const Cornell cornell(settings.fixtures);
    // The sections in order, each by its key in --json's document.
    const std::vector<std::pair<std::string, std::function<Section()>>> items = {
        {"form_factors", [&] { return FormFactors(settings, machine, steps); }},
        {"form_factor_rows", [&] { return FormFactorRowsOnCornell(settings, machine, cornell, steps); }},
        {"radiosity", [&] { return Radiosity(settings, machine, cornell, steps); }},
        {"scaling", [&] { return Scaling(settings, machine, cornell, steps); }},
        {"detection", [&] { return Detection(settings, machine, steps); }},
        {"forward_vs_cycles", [&] { return ForwardVsCycles(settings, machine, cornell, steps); }},
        {"recovery_budget", [&] { return RecoveryBudget(settings, machine, steps); }},
        {"tessellation", [&] { return Tessellation(settings, machine, steps); }},
        {"family", [&] { return Family(settings, machine, steps); }},
        {"serve", [&] { return Serve(settings, machine, steps); }}};
    for (const std::string& name : options->only)
      if (std::none_of(items.begin(), items.end(), [&](const auto& item) { return item.first == name; }))
        throw InputError("--only", "",
                         "'" + name +
                             "' is no section; expected one of form_factors, form_factor_rows, "
                             "radiosity, scaling, detection, forward_vs_cycles, recovery_budget, "
                             "tessellation, family, serve");
    std::vector<Section> sections;
    std::vector<std::string> keys;
    for (const auto& [key, measure] : items)
      if (options->only.empty() || std::count(options->only.begin(), options->only.end(), key)) {
        keys.push_back(key);
        sections.push_back(measure());
      }
    steps.Done();
    // All measured: write each file atomically.
    const std::filesystem::path out(options->out);
    std::filesystem::create_directories(out);
    nlohmann::json written = nlohmann::json::array();
    for (const Section& section : sections)
      for (const auto& [name, contents] : section.files) {
        WriteFileAtomic(out / name, contents);
        written.push_back((out / name).string());
      }
    const double seconds = SecondsSince(start);
    if (options->output.json) {
      nlohmann::json doc = {{"quick", options->quick},
                            {"machine",
                             {{"cores", machine.cores},
                              {"cpu", machine.cpu},
                              {"date", machine.date},
                              {"load_average", machine.load}}},
                            {"not_implemented", kNotImplemented},
                            {"seconds", seconds},
                            {"written", written}};
      for (size_t i = 0; i < sections.size(); ++i) doc[keys[i]] = sections[i].summary;
      PrintJson(doc);
      return 0;
    }
    if (options->output.quiet) return 0;
    std::cout << "bench" << (options->quick ? " --quick" : "") << " on " << machine.Line() << "\n";
    for (const Section& section : sections)
      for (const std::string& line : section.lines) std::cout << "  " << line << "\n";
    for (const std::string& line : kNotImplemented) std::cout << "  " << line << "\n";
    std::cout << "wrote " << written.size() << " files into " << options->out << " in "
              << Fmt(seconds, "%.1f") << " s\n";
    return 0;
  }
}

}  // namespace
}  // namespace lumiere

// Exit codes as lumiere's: 0 success, 1 runtime failure, 2 bad input or
// usage, 130 interrupted (nothing written).
int main(int argc, char** argv) {
  lumiere::InstallSignalHandlers(/*watchdog=*/false);
  return lumiere::RunWithExitCodes(
      [&] { return lumiere::BenchMain(argc, argv, [] { return lumiere::SignalReceived() != 0; }); },
      lumiere::SignalReceived);
}
