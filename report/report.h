// report.html: one self-contained page (pictures embedded) that a person
// reads to see what lumiere found and why.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/io/display.h"
#include "core/io/image.h"

namespace lumiere {

struct ReportPicture {
  std::string title;
  std::string caption;
  std::filesystem::path png;  // written beforehand
  bool texels = false;        // a texture map: shown enlarged, texels kept sharp
};

// One stage of the run: its time and the rays it traced (RayCaster::RaysTraced).
struct ReportStage {
  std::string key;   // materials.json's name for it: "register", "recovery", ...
  std::string name;  // for people, with its figures
  double seconds = 0;
  uint64_t rays = 0;
};

struct ReportInput {
  std::string bundle;
  nlohmann::json materials;     // materials.json
  nlohmann::json registration;  // registration.json
  std::vector<ReportPicture> pictures;
  std::vector<ReportStage> stages;
  size_t elements = 0;     // radiosity elements
  double final_error = 0;  // the spec's error over all usable pixels, final synthetic image
  // Every diffuse pass of every round (core/inverse/ladder.h's Recovery): the error
  // over all observed pixels, where each round's passes begin, and per
  // fitted object (name) its own error per pass, -1 where not fitted.
  std::vector<double> error_per_iteration;
  std::vector<int> round_start;
  std::vector<std::pair<std::string, std::vector<double>>> object_error_per_iteration;
  double difference_range = 0;  // the colour bar's +/- radiance
  // Per object: the luminance histograms of its usable pixels in the photo
  // and in the synthetic image, over [0, histogram_top] radiance.
  struct Histogram {
    std::string object;
    std::vector<double> photo, synthetic;  // fractions of its pixels per bin
    double top = 0;
  };
  std::vector<Histogram> histograms;
};

// Luminance histograms (bins over [0, top]) of `photo` and `synthetic` on
// the pixels listed.
ReportInput::Histogram MakeHistogram(const std::string& object, const Image& photo, const Image& synthetic,
                                     const std::vector<size_t>& pixels, int bins = 32);

// Index map -> a picture: each value its own colour (0, nothing, black).
Image IndexPicture(const std::vector<uint16_t>& ids, int width, int height);

// Signed values -> blue (negative), white (0), red (positive), at +/- range.
Image Diverging(const Image& signed_values, float range);

void WriteReport(const std::filesystem::path& path, const ReportInput& input);

}  // namespace lumiere
