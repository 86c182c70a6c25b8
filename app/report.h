// report.html: one self-contained page (pictures embedded) that a person
// reads to see what lumiere found and why.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/display.h"
#include "core/image.h"

namespace lumiere {

struct ReportPicture {
  std::string title;
  std::string caption;
  std::filesystem::path png;  // written beforehand
};

struct ReportInput {
  std::string bundle;
  nlohmann::json materials;     // materials.json
  nlohmann::json registration;  // registration.json
  std::vector<ReportPicture> pictures;
  std::vector<std::pair<std::string, double>> stages;  // name, seconds
  std::vector<double> error_per_iteration;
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
