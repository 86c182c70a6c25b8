// `lumiere response BUNDLE --out DIR`: recovers the camera's response from an
// exposure bracket (Debevec-Malik, black and saturated codes masked) and
// merges the bracket into one radiance image (docs/radiometry.md).
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "calib/bracket.h"
#include "cli/output.h"
#include "core/base/error.h"
#include "core/base/json_field.h"
#include "core/base/output_folder.h"
#include "core/base/text_file.h"
#include "core/io/image_io.h"

namespace lumiere {

namespace {

constexpr const char* kRelative = "relative: linear value per second of exposure_time_s x analog_gain";

// The fit's figures per channel, for summary.json.
nlohmann::json FitJson(const RecoveredResponse& response) {
  nlohmann::json fit = nlohmann::json::array();
  for (int c = 0; c < 3; ++c)
    fit.push_back({{"channel", std::string(1, "RGB"[c])},
                   {"rms_stops", response.rms_stops[c]},
                   {"samples", response.samples[c]},
                   {"measurements", response.measurements[c]},
                   {"monotonic_fixes", response.monotonic_fixes[c]},
                   {"measured_codes", response.measured_codes[c]}});
  return fit;
}

}  // namespace

CommandRun AddResponseCommand(CLI::App& app) {
  struct Options {
    std::string bundle, out;
    std::vector<int> shots;
    OutputFlags output;
    ResponseRecoveryOptions recovery;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand(
      "response",
      "Recover the camera response from an exposure bracket and merge the bracket into one radiance image");
  command
      ->add_option("BUNDLE", options->bundle,
                   "The bundle folder (one frame per shot, each with exposure_time_s)")
      ->required();
  command
      ->add_option(
          "--out", options->out,
          "Output folder: response.json, radiance.exr, saturated.png (replaced as a whole when done)")
      ->required();
  command->add_option("--shots", options->shots, "The shots that form the bracket, e.g. 0,1,2 (default: all)")
      ->delimiter(',');
  command->add_option("--lambda", options->recovery.lambda, "Smoothness weight of the response curve")
      ->check(CLI::Range(1e-3, 1e4))
      ->capture_default_str();
  command->add_option("--samples", options->recovery.samples, "Pixels sampled per channel")
      ->check(CLI::Range(16, 100000))
      ->capture_default_str();
  command
      ->add_option("--black-margin", options->recovery.black_margin,
                   "Codes at or below this are black (not used)")
      ->check(CLI::Range(0, 60))
      ->capture_default_str();
  command
      ->add_option("--saturation-margin", options->recovery.saturation_margin,
                   "Codes at or above 255 minus this are saturated (not used)")
      ->check(CLI::Range(0, 60))
      ->capture_default_str();
  AddOutputFlags(command, &options->output, "Print the summary (summary.json) as JSON on stdout");

  return [options] {
    options->out = CheckOutputFolder("--out", options->out, {options->bundle}, false).string();
    const Bundle bundle = LoadBundle(options->bundle);
    const BundleBracket bracket = LoadBracket(bundle, options->shots);
    PrintWarnings(options->output, bundle.warnings);
    PrintWarnings(options->output, bracket.warnings);
    const RecoveredResponse response = RecoverResponse(bracket.bracket, options->recovery);
    MergedBracket merged = MergeBracket(bracket.bracket, response);
    // Linear per unit relative exposure -> radiance (unit of Ke) when
    // frames.json gives the exposure scale (radiance = linear / exposure_scale).
    if (bracket.scale_per_exposure)
      for (float& v : merged.radiance.pixels) v = float(v / *bracket.scale_per_exposure);

    nlohmann::json frames = nlohmann::json::array();
    for (size_t j = 0; j < bracket.frames.size(); ++j) {
      const Frame& f = bundle.frames[bracket.frames[j]];
      frames.push_back({{"file", f.file},
                        {"shot", f.shot},
                        {"relative_exposure", bracket.bracket.exposures[j].relative_exposure}});
    }
    const nlohmann::json fit = FitJson(response);
    const size_t pixels = merged.saturated.size();
    nlohmann::json summary = {
        {"bundle", options->bundle},
        {"frames", frames},
        {"response", "response.json"},
        {"lambda", response.lambda},
        {"black_code", response.black_code},
        {"saturation_code", response.saturation_code},
        {"fit", fit},
        {"pixels", pixels},
        {"saturated_in_all_frames", merged.saturated_pixels},
        {"black_in_all_frames", merged.black_pixels},
        {"radiance", "radiance.exr"},
        {"radiance_unit", bracket.scale_per_exposure ? "Ke (frames.json exposure_scale)" : kRelative}};
    if (bracket.scale_per_exposure) summary["scale_per_exposure"] = *bracket.scale_per_exposure;

    StagedDir out(options->out);
    const auto& dir = out.path();
    nlohmann::json file = response.ToResponseFile();
    file["lumiere"]["bundle"] = options->bundle;
    file["lumiere"]["frames"] = frames;
    WriteFileAtomic(dir / "response.json", ToJsonText(file, 1) + "\n");
    WriteImage(dir / "radiance.exr", merged.radiance, /*full_float=*/true,
               LumiereMetadata("the bracket merged through the fitted response (R G B)",
                               bracket.scale_per_exposure
                                   ? "radiance in the bundle's unit (that of Ke; frames.json exposure_scale)"
                                   : kRelative));
    Image mask(merged.radiance.width, merged.radiance.height, 1);
    for (size_t p = 0; p < pixels; ++p) mask.pixels[p] = merged.saturated[p] ? 1.f : 0.f;
    WriteImage(dir / "saturated.png", mask);
    WriteFileAtomic(dir / "summary.json", ToJsonText(summary, 1) + "\n");
    out.Commit();

    if (options->output.json) {
      summary["written"] = FilesUnder(options->out);
      PrintJson(summary);
    } else if (!options->output.quiet) {
      std::cout << std::fixed << std::setprecision(4);
      std::cout << "bracket of " << frames.size() << " exposures; response (Debevec-Malik, lambda "
                << response.lambda << ", codes " << response.black_code + 1 << ".."
                << response.saturation_code - 1 << " used):\n";
      for (const auto& f : fit)
        std::cout << "  " << f["channel"].get<std::string>() << ": fit RMS " << f["rms_stops"].get<double>()
                  << " stops over " << f["measurements"].get<int>() << " measurements of "
                  << f["samples"].get<int>() << " pixels, codes " << f["measured_codes"][0].get<int>() << ".."
                  << f["measured_codes"][1].get<int>() << " measured\n";
      std::cout << "saturated in all frames: " << merged.saturated_pixels << " of " << pixels
                << " pixels; black in all: " << merged.black_pixels << "\n";
      std::cout << "wrote " << options->out << "/ (response.json, radiance.exr in "
                << (bracket.scale_per_exposure ? "radiance, unit of Ke" : "relative units")
                << ", saturated.png, summary.json)\n";
    }
    return 0;
  };
}

}  // namespace lumiere
