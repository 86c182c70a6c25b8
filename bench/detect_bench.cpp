// Tag detection: lumiere's TagDetector against libapriltag called directly,
// on the same image with the same settings, in the same run (the detection speed goal: within
// 1.2x). The image is the diffuse-room fixture's 640x480 photo, four tags of
// 30-45 px.
#include <benchmark/benchmark.h>

extern "C" {
#include <apriltag.h>
#include <tag36h11.h>
}

#include "calib/tag_detector.h"

namespace {

const lumiere::GreyImage& RoomPhoto() {
  static const lumiere::GreyImage image = lumiere::ReadGreyImage(
      LUMIERE_SOURCE_DIR "/fixtures/room_diffuse/bundle/frames/frame0.png", "frame0.png");
  return image;
}

void BM_LibraryDetect(benchmark::State& state) {
  const double decimate = state.range(0);
  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* detector = apriltag_detector_create();
  apriltag_detector_add_family_bits(detector, family, 2);
  detector->quad_decimate = float(decimate);
  detector->nthreads = 1;
  const auto& photo = RoomPhoto();
  image_u8_t im{photo.width, photo.height, photo.width, const_cast<uint8_t*>(photo.pixels.data())};
  int found = 0;
  for (auto _ : state) {
    zarray_t* detections = apriltag_detector_detect(detector, &im);
    found = zarray_size(detections);
    apriltag_detections_destroy(detections);
  }
  state.counters["tags"] = found;
  apriltag_detector_destroy(detector);
  tag36h11_destroy(family);
}

void BM_LumiereDetect(benchmark::State& state) {
  lumiere::TagDetectorOptions options;
  options.decimate = state.range(0);
  const lumiere::TagDetector detector(options);
  size_t found = 0;
  for (auto _ : state) found = detector.Detect(RoomPhoto()).size();
  state.counters["tags"] = double(found);
}

BENCHMARK(BM_LibraryDetect)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LumiereDetect)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace
