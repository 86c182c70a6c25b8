// Replay speed (the replay speed goal: replay is limited by image decoding, within 1.2x
// of OpenImageIO's own decode time for the same files). Baseline: each
// frame file opened and decoded by OpenImageIO directly (ImageInput::open,
// read_image to float). Replay: lumiere's ReplaySource over the bundle,
// decoding every frame (bundle parsed once, outside the loop, as a capture
// would). Same files, same run.
#include <OpenImageIO/imageio.h>
#include <benchmark/benchmark.h>

#include "capture/replay_source.h"
#include "core/io/bundle.h"

namespace {

const char* const kBundles[] = {"room_diffuse", "cornell"};

std::filesystem::path BundlePath(int which) {
  return std::filesystem::path(LUMIERE_SOURCE_DIR) / "fixtures" / kBundles[which] / "bundle";
}

void BM_OiioDecode(benchmark::State& state) {
  const lumiere::Bundle bundle = lumiere::LoadBundle(BundlePath(int(state.range(0))));
  std::vector<float> pixels;
  for (auto _ : state) {
    for (const lumiere::Frame& f : bundle.frames) {
      auto input = OIIO::ImageInput::open(f.path.string());
      const OIIO::ImageSpec& spec = input->spec();
      pixels.resize(size_t(spec.width) * spec.height * spec.nchannels);
      input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data());
      benchmark::DoNotOptimize(pixels.data());
    }
  }
  state.SetLabel(kBundles[state.range(0)]);
  state.counters["frames/s"] = benchmark::Counter(double(bundle.frames.size()) * double(state.iterations()),
                                                  benchmark::Counter::kIsRate);
}

void BM_ReplayDecode(benchmark::State& state) {
  lumiere::ReplaySource source(BundlePath(int(state.range(0))), /*realtime=*/false, /*decode=*/true);
  size_t frames = 0;
  for (auto _ : state) {
    source.Start();
    while (auto frame = source.Next(0)) {
      benchmark::DoNotOptimize(frame->rgb.pixels.data());
      ++frames;
    }
  }
  state.SetLabel(kBundles[state.range(0)]);
  state.counters["frames/s"] = benchmark::Counter(double(frames), benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_OiioDecode)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReplayDecode)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
