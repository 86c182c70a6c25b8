// `lumiere flatfield UNIFORM... --out FLAT.exr [--dark DARK...]`: the flat
// field (vignetting) and the black level from photos of a uniform surface and
// of dark frames, for frames.json's `flat_field` and `black_level`.
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "calib/flat_field.h"
#include "cli/output.h"
#include "core/base/error.h"
#include "core/base/json_field.h"
#include "core/io/image_io.h"
#include "core/io/response.h"

namespace lumiere {

CommandRun AddFlatFieldCommand(CLI::App& app) {
  struct Options {
    std::vector<std::string> uniform, dark;
    std::string out, response = "srgb";
    OutputFlags output;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand(
      "flatfield",
      "Fit the flat field (vignetting) and black level from photos of a uniform surface and dark frames");
  command
      ->add_option("UNIFORM", options->uniform, "Photos of a uniformly lit uniform surface filling the view")
      ->required();
  command->add_option("--out", options->out, "The flat field to write (EXR, 1 at the image centre)")
      ->required();
  command->add_option("--dark", options->dark, "Dark frames (lens capped, same settings): the black level");
  command->add_option("--response", options->response, "The photos' response: linear, srgb or gamma:G")
      ->capture_default_str();
  AddOutputFlags(command, &options->output, "Print the fit as JSON on stdout");
  return [options] {
    std::unique_ptr<Response> response;
    try {
      response = MakeAnalyticResponse(options->response);
    } catch (const std::invalid_argument&) {
    }
    if (!response)
      throw InputError("--response", "", "expected linear, srgb or gamma:G, got '" + options->response + "'");
    std::vector<Image> uniform, dark;
    std::vector<std::vector<uint8_t>> saturated;
    auto read = [&](const std::string& file, std::vector<uint8_t>* clipped) {
      ImageHeader header;
      Image image = ReadImageRgb(file, file, &header);
      if (!uniform.empty() && (image.width != uniform[0].width || image.height != uniform[0].height))
        throw InputError(file, "",
                         "is " + std::to_string(image.width) + "x" + std::to_string(image.height) + ", " +
                             options->uniform[0] + " is " + std::to_string(uniform[0].width) + "x" +
                             std::to_string(uniform[0].height));
      if (clipped) clipped->assign(size_t(image.width) * image.height, 0);
      for (size_t i = 0; i < image.pixels.size(); ++i) {
        if (clipped && !header.is_float && response->Saturated(image.pixels[i])) (*clipped)[i / 3] = 1;
        image.pixels[i] = float(response->ToLinear(image.pixels[i], int(i % 3)));
      }
      return image;
    };
    for (const std::string& f : options->uniform) {
      saturated.emplace_back();
      uniform.push_back(read(f, &saturated.back()));
    }
    for (const std::string& f : options->dark) dark.push_back(read(f, nullptr));
    const FlatFieldFit fit = FitFlatField(uniform, saturated, dark);
    WriteImage(options->out, fit.flat, /*full_float=*/true,
               LumiereMetadata("the flat field: each pixel's sensitivity relative to the mean (divide by it)",
                               "ratio, 1 = the mean sensitivity"));
    const nlohmann::json summary = {
        {"flat_field", options->out},           {"black_level", fit.black_level},
        {"corner_falloff", fit.corner_falloff}, {"fit_rms", fit.fit_rms},
        {"saturated_pixels", fit.saturated},    {"photos", options->uniform.size()},
        {"dark_frames", options->dark.size()},  {"written", {options->out}}};
    if (options->output.json) {
      PrintJson(summary);
    } else if (!options->output.quiet) {
      std::cout << std::fixed << std::setprecision(4) << "flat field: corners at " << fit.corner_falloff[0]
                << " " << fit.corner_falloff[1] << " " << fit.corner_falloff[2]
                << " of the centre (R G B), fit RMS " << 100 * fit.fit_rms << "%, " << fit.saturated
                << " saturated pixels left out; black level " << fit.black_level
                << (options->dark.empty() ? " (no dark frame)" : "") << "; wrote " << options->out
                << "\nin frames.json: \"flat_field\": \"" << options->out
                << "\" (bundle-relative), \"black_level\": " << fit.black_level << "\n";
    }
    return 0;
  };
}

}  // namespace lumiere
