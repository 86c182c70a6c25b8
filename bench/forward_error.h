// The forward renderer's image error against a reference render, as the forward accuracy goal
// states its goal and tests/forward_vs_cycles_test.cpp measures it: the
// relative mean absolute radiance error
//     sum |L - L_ref| / sum L_ref
// over the three channels of the counted pixels: those the usable mask
// keeps at radius 2 (contours +- 1 pixel left out), on an object of the
// scene that does not emit (the light, the tags' papers and empty pixels
// left out). L_ref is the reference's stored value over its exposure_scale.
// Header-only: `lumiere bench` (app/bench_command.cpp) and
// lumiere_form_factor_chart (bench/form_factor_bench.cpp) share it.
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/checks/usable_mask.h"
#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/geometry/scene.h"
#include "core/io/bundle.h"
#include "core/io/image.h"
#include "core/render/index_map.h"

namespace lumiere {

// The pixels the error counts, for one view.
struct CountedPixels {
  int width = 0, height = 0;
  std::vector<uint8_t> counted;  // 1 = counted, per pixel, row-major
};

inline CountedPixels PixelsCounted(const Scene& scene, const TagSet* tags, const Camera& camera,
                                   const Rigid3d& cam_from_world) {
  const IndexMap map = RenderIndexMap(scene, tags, camera, cam_from_world);
  UsableMaskOptions mask_options;
  mask_options.radius = 2;  // contours +- 1 pixel
  const UsableMask mask = ComputeUsableMask(map, mask_options);
  CountedPixels out;
  out.width = map.width, out.height = map.height;
  out.counted.assign(mask.usable.size(), 0);
  for (size_t i = 0; i < mask.usable.size(); ++i) {
    const int object = int(map.ids[i]) - 1;  // 0 empty; 1000 + id a tag's paper
    out.counted[i] = mask.usable[i] && object >= 0 && object < int(scene.objects.size()) &&
                     !scene.ObjectEmits(scene.objects[object]);
  }
  return out;
}

// `image` in radiance (the unit of Ke), `reference` as stored
// (reference_scale x radiance), both RGB at the counted pixels' size.
inline double RelativeRadianceError(const CountedPixels& pixels, const Image& image, const Image& reference,
                                    double reference_scale) {
  auto check = [&](const Image& i, const char* what) {
    if (i.width != pixels.width || i.height != pixels.height || i.channels != 3)
      throw std::invalid_argument(std::string(what) + " is " + std::to_string(i.width) + "x" +
                                  std::to_string(i.height) + "x" + std::to_string(i.channels) +
                                  ", expected " + std::to_string(pixels.width) + "x" +
                                  std::to_string(pixels.height) + "x3");
  };
  check(image, "the image");
  check(reference, "the reference");
  double difference = 0, sum = 0;
  for (size_t i = 0; i < pixels.counted.size(); ++i) {
    if (!pixels.counted[i]) continue;
    for (int c = 0; c < 3; ++c) {
      difference += std::abs(image.pixels[3 * i + c] - reference.pixels[3 * i + c] / reference_scale);
      sum += reference.pixels[3 * i + c] / reference_scale;
    }
  }
  return difference / sum;
}

// The mean of each factor x factor block of pixels: what a renderer with a
// one-pixel box filter (each sample uniform over its pixel, as the fixtures'
// Cycles renders) converges to at 1/factor of the resolution, same view.
inline Image BoxDownsample(const Image& image, int factor) {
  if (factor < 1 || image.width % factor || image.height % factor)
    throw std::invalid_argument("BoxDownsample: " + std::to_string(image.width) + "x" +
                                std::to_string(image.height) + " is not a multiple of " +
                                std::to_string(factor));
  Image out(image.width / factor, image.height / factor, image.channels);
  const float weight = 1.0f / float(factor * factor);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      for (int c = 0; c < image.channels; ++c)
        out.at(x / factor, y / factor, c) += weight * image.at(x, y, c);
  return out;
}

}  // namespace lumiere
