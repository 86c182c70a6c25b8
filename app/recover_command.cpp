// `lumiere recover BUNDLE --out DIR`: registers the camera, simulates the
// room's global illumination and recovers each object's reflectance by the
// ladder, writing the spec's material output (pipeline/recover.h).
#include <iomanip>
#include <iostream>

#include "app/commands.h"
#include "app/recover.h"
#include "cli/flags.h"
#include "cli/output.h"
#include "cli/signals.h"
#include "core/base/json_field.h"

namespace lumiere {
namespace {

// The objects' models and parameters, and the stages' times, for people.
void PrintSummary(const RecoverResult& result) {
  std::cout << std::fixed << std::setprecision(3);
  for (const auto& [name, m] : result.materials["objects"].items()) {
    std::cout << "  " << std::left << std::setw(16) << name << std::right << std::setw(11)
              << m["model"].get<std::string>();
    if (m.contains("rd"))
      std::cout << "  rd " << m["rd"][0].get<double>() << " " << m["rd"][1].get<double>() << " "
                << m["rd"][2].get<double>();
    if (m.contains("error")) std::cout << "  error " << m["error"].get<double>();
    if (m.contains("Ke"))
      std::cout << "  Ke " << m["Ke"][0].get<double>() << " " << m["Ke"][1].get<double>() << " "
                << m["Ke"][2].get<double>();
    if (m.contains("why")) std::cout << "  (" << m["why"].get<std::string>() << ")";
    std::cout << "\n";
  }
  double total = 0;
  for (const ReportStage& s : result.stages) {
    std::cout << "  " << std::setprecision(2) << std::setw(6) << s.seconds << " s " << std::setw(12) << s.rays
              << " rays  " << s.name << "\n";
    total += s.seconds;
  }
  std::cout << "recovered in " << total << " s; wrote " << result.out.string()
            << "/ (materials.json, synthetic.exr, "
            << "difference.exr, index.png, registration.json, report.html)\n";
}

}  // namespace

CommandRun AddRecoverCommand(CLI::App& app, const std::function<bool()>& interrupted) {
  auto options = std::make_shared<RecoverSettings>();
  RecoverRequest& request = options->request;
  CLI::App* command = app.add_subcommand(
      "recover",
      "Register, simulate the global illumination and recover each surface's reflectance by the simplest "
      "model that "
      "explains the photo (diffuse, mirror, diffuse + mirror, isotropic or anisotropic Ward)");
  command->add_option("BUNDLE", request.bundle, "The bundle folder")->required();
  command->add_option("--out", request.out, "Output folder (replaced as a whole when done)")->required();
  command->add_flag("--force", request.force,
                    "Replace --out even when it is a folder that is not an earlier lumiere output");
  CLI::Option* element_size =
      command
          ->add_option("--element-size", request.element_size,
                       "Radiosity element size, metres (default: the model's largest extent / 16)")
          ->check(CLI::Range(0.005, 10.0));
  command
      ->add_option(
          "--budget", request.budget,
          "Seconds for the whole command, from its start: the finest setting (elements, rays, passes) "
          "predicted to fit, from a pilot on this scene and machine; a plan, not a deadline "
          "(docs/budget.md)")
      ->check(CLI::Range(0.1, 3600.0))
      ->excludes(element_size);
  command->add_option("--iterations", request.recovery.max_iterations, "Most inverse iterations")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  command
      ->add_option_function<std::string>(
          "--diffuse-solver",
          [options](const std::string& name) {
            options->request.recovery.solver =
                name == "joint" ? DiffuseSolver::kJoint : DiffuseSolver::kIterate;
          },
          "How the diffuse passes correct the reflectances: joint (Newton on all at once, the default) or "
          "iterate (each object to its own least squares in turn; docs/ladder.md)")
      ->check(CLI::IsMember({"iterate", "joint"}));
  command
      ->add_option("--threshold-factor", request.ladder.threshold_factor,
                   "The ladder's thresholds: this factor times the larger of the image noise and the forward "
                   "model's error on the tags' paper (docs/ladder.md)")
      ->check(CLI::Range(1.0, 100.0))
      ->capture_default_str();
  command->add_flag(
      "--single-frame", request.single_frame,
      "Read one frame even when the shots form an exposure bracket (default: merge the bracket)");
  command->add_option(
      "--registration", request.registration,
      "Reuse an earlier registration.json (from `lumiere register`) instead of detecting the tags");
  AddMaxMemoryFlag(command, &request.max_memory_gib);
  command->add_flag("--quiet", options->quiet, "No progress or summary on the terminal");
  command->add_flag("--json", options->json, "Print materials.json on stdout");
  return [options, interrupted] {
    RunRecover(*options, interrupted);
    return 0;
  };
}

RecoverResult RunRecover(const RecoverSettings& settings, const std::function<bool()>& interrupted,
                         const std::string& left_if_cancelled) {
  if (!left_if_cancelled.empty()) SetWatchdogNote(left_if_cancelled);
  TerminalProgress progress(settings.quiet, interrupted, settings.json);
  RecoverResult result;
  try {
    result = Recover(settings.request, progress, CancelToken(interrupted));
  } catch (const Cancelled&) {
    if (left_if_cancelled.empty()) throw;
    throw Cancelled(left_if_cancelled);
  } catch (const std::exception&) {
    // A failure after a signal is the signal's (as RunWithExitCodes takes
    // it), and what is left is what the caller says.
    if (left_if_cancelled.empty() || !interrupted()) throw;
    throw Cancelled(left_if_cancelled);
  }
  progress.Done();
  if (settings.json)
    std::cout << ToJsonText(result.materials, 2) << "\n";
  else if (!settings.quiet)
    PrintSummary(result);
  return result;
}

}  // namespace lumiere
