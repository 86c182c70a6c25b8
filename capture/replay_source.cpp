#include "capture/replay_source.h"

#include <thread>

#include "core/base/text_file.h"
#include "core/io/image_io.h"

namespace lumiere {

ReplaySource::ReplaySource(const std::filesystem::path& bundle, bool realtime, bool decode)
    : bundle_(LoadBundle(bundle)), realtime_(realtime), decode_(decode) {}

void ReplaySource::Start() {
  next_ = 0;
  start_ = std::chrono::steady_clock::now();
}

std::optional<CapturedFrame> ReplaySource::Next(int) {
  if (next_ >= bundle_.frames.size()) return std::nullopt;
  const Frame& f = bundle_.frames[next_];
  CapturedFrame out;
  out.encoded = ReadTextFile(f.path, (bundle_.root / f.file).string());
  out.extension = f.path.extension().string();
  if (decode_) out.rgb = DecodeImageRgb(out.encoded, out.extension, (bundle_.root / f.file).string());
  out.response = f.response->Name();
  out.exposure_scale = f.exposure_scale;
  out.exposure_time_s = f.exposure_time_s;
  out.analog_gain = f.analog_gain;
  out.sequence = uint32_t(next_);
  out.shot = f.shot;
  double timestamp = double(next_);
  if (f.timestamp) {
    try {
      timestamp = std::stod(*f.timestamp);
    } catch (...) {
    }
  }
  out.timestamp_s = timestamp;
  if (realtime_) {
    if (!first_timestamp_) first_timestamp_ = timestamp;
    std::this_thread::sleep_until(start_ + std::chrono::duration<double>(timestamp - *first_timestamp_));
  }
  ++next_;
  return out;
}

}  // namespace lumiere
