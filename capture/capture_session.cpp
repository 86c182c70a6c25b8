#include "capture/capture_session.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/base/error.h"
#include "core/base/seconds.h"
#include "core/base/text_file.h"
#include "core/io/bundle.h"
#include "core/io/image_io.h"

namespace lumiere {

void CaptureOptions::Check() const {
  if (frames < 0 || frames > 100000)
    throw CaptureError("--frames must be 0 (all) to 100000", CaptureFailure::kRequest);
  if (exposure_us && !(*exposure_us > 0))
    throw CaptureError("--exposure-us must be positive", CaptureFailure::kRequest);
  if (gain && !(*gain >= 0)) throw CaptureError("--gain must be >= 0", CaptureFailure::kRequest);
  if (!bracket_stops.empty() && !exposure_us)
    throw CaptureError("--bracket needs --exposure-us (its base)", CaptureFailure::kRequest);
  for (double s : bracket_stops)
    if (!std::isfinite(s) || std::abs(s) > 16)
      throw CaptureError("bracket stops must be within -16..16", CaptureFailure::kRequest);
  if (timeout_ms < 1) throw CaptureError("--timeout-ms must be positive", CaptureFailure::kRequest);
}

CaptureSummary RunCapture(FrameSource& source, const CaptureOptions& options,
                          const std::filesystem::path& out, const std::function<bool()>& interrupted) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  StagedDir staged(out, "bundle");
  std::filesystem::create_directories(staged.path() / "frames");
  if (options.scene) {
    for (const char* name : kSceneFolderFiles) {
      const auto from = *options.scene / name;
      if (std::filesystem::exists(from)) std::filesystem::copy_file(from, staged.path() / name);
    }
  }
  // One exposure, or each of the bracket's, in order.
  std::vector<std::optional<double>> exposures;
  if (options.bracket_stops.empty()) exposures.push_back(options.exposure_us);
  for (double stop : options.bracket_stops) exposures.push_back(*options.exposure_us * std::pow(2.0, stop));

  std::vector<FrameRecord> frames;
  CaptureSummary summary;
  int shot = 0;
  bool started = false;
  for (const auto& exposure : exposures) {
    const ExposureSettings applied = source.Configure({exposure, options.gain});
    if (!started) {
      source.Start();
      started = true;
    } else {
      // The new exposure shows only after the pipeline has flushed.
      for (int i = 0; i < source.SettleFrames(); ++i)
        if (!source.Next(options.timeout_ms)) break;
    }
    for (int k = 0; options.frames == 0 || k < options.frames; ++k) {
      if (interrupted()) throw Cancelled();
      auto frame = source.Next(options.timeout_ms);
      if (!frame) {
        summary.ended = source.Ended();
        break;
      }
      char name[64];
      std::snprintf(name, sizeof name, "frames/frame%04d", summary.frames);
      std::string file = name;
      if (!frame->encoded.empty()) {
        file += frame->extension;
        WriteFileAtomic(staged.path() / file, frame->encoded);
      } else {
        file += ".png";
        WriteImage(staged.path() / file, frame->rgb);
      }
      FrameRecord record;
      record.file = file;
      record.response = frame->response;
      record.shot = frame->shot >= 0 ? frame->shot : shot;
      record.timestamp_s = frame->timestamp_s;
      record.device = source.Device();
      record.exposure_scale = frame->exposure_scale;
      record.exposure_time_s = frame->exposure_time_s;
      if (!record.exposure_time_s && applied.exposure_us)
        record.exposure_time_s = *applied.exposure_us * 1e-6;
      record.analog_gain = frame->analog_gain;
      if (!record.analog_gain && applied.gain) record.analog_gain = *applied.gain;
      frames.push_back(record);
      ++summary.frames;
      ++shot;
    }
    if (!summary.ended.empty()) break;
  }
  source.Stop();
  summary.dropped = source.Dropped();
  if (summary.frames == 0)
    throw CaptureError(source.Device() + ": no frame captured" +
                       (summary.ended.empty() ? "" : " (" + summary.ended + ")"));
  WriteFileAtomic(staged.path() / "frames.json", FramesJsonText(frames));
  staged.Commit();
  summary.seconds = SecondsSince(start);
  return summary;
}

}  // namespace lumiere
