#include "service/preview.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "calib/edge_blur.h"
#include "calib/registration.h"
#include "capture/devices.h"
#include "capture/replay_source.h"
#include "core/base/error.h"
#include "core/base/text_file.h"
#include "core/io/display.h"

namespace lumiere {
namespace {

// A frame clipped over this fraction of its pixels (codes >= 250) is called
// over-exposed: 1% is about the area of one 40-pixel tag in a 640 x 480 frame,
// the size below which a clipped highlight is a lamp, not the exposure.
constexpr double kClippedFraction = 0.01;
constexpr int kClippedCode = 250;
constexpr int kMaxReplayFrames = 16;

class ReplayInput final : public PreviewInput {
 public:
  ReplayInput(const std::filesystem::path& bundle, double fps)
      : name_("replay:" + bundle.string()), fps_(fps) {
    ReplaySource source(bundle, false, /*decode=*/true);
    source.Start();
    while (frames_.size() < kMaxReplayFrames) {
      std::optional<CapturedFrame> f = source.Next(0);
      if (!f) break;
      frames_.push_back(ToRgb8(f->response == "srgb" ? f->rgb : ToDisplay(f->rgb, DisplayScale(f->rgb))));
    }
    if (frames_.empty()) throw InputError(bundle.string() + "/frames.json", "", "no frame to preview");
    next_time_ = std::chrono::steady_clock::now();
  }
  std::optional<Frame> Next(int timeout_ms) override {
    next_time_ += std::chrono::microseconds(int64_t(1e6 / fps_));
    const auto now = std::chrono::steady_clock::now();
    if (next_time_ > now)
      std::this_thread::sleep_for(std::min(
          next_time_ - now, std::chrono::steady_clock::duration(std::chrono::milliseconds(timeout_ms))));
    else
      next_time_ = now;
    const size_t index = count_ % frames_.size();
    const Rgb8& base = frames_[index];
    const int shift = int(count_ % 3);
    ++count_;
    Frame out;
    out.source_frame = int(index);
    out.rgb.width = base.width;
    out.rgb.height = base.height;
    out.rgb.pixels.resize(base.pixels.size());
    std::uniform_int_distribution<int> noise(-2, 2);
    const size_t row = size_t(base.width) * 3;
    for (int y = 0; y < base.height; ++y)
      for (int x = 0; x < base.width; ++x) {
        const int from = std::max(0, x - shift);
        for (int c = 0; c < 3; ++c) {
          const int v = base.pixels[y * row + size_t(from) * 3 + c] + noise(random_);
          out.rgb.pixels[y * row + size_t(x) * 3 + c] = uint8_t(std::clamp(v, 0, 255));
        }
      }
    return out;
  }
  std::string Name() const override { return name_; }
  bool HoldsCamera() const override { return false; }

 private:
  std::string name_;
  double fps_;
  std::vector<Rgb8> frames_;
  uint64_t count_ = 0;
  std::minstd_rand random_{12345};
  std::chrono::steady_clock::time_point next_time_;
};

class DeviceInput final : public PreviewInput {
 public:
  DeviceInput(const std::string& spec, int width) : spec_(spec), width_(width) {}
  void Open() override {
    source_ = OpenFrameSource(spec_, width_, false);
    source_->Configure({});
    source_->Start();
  }
  void Close() override {
    if (source_) source_->Stop();
    source_.reset();
  }
  std::optional<Frame> Next(int timeout_ms) override {
    if (!source_) Open();
    std::optional<CapturedFrame> f = source_->Next(timeout_ms);
    if (!f) {
      const std::string why = source_->Ended();
      if (!why.empty()) throw CaptureError(spec_ + ": " + why);
      return std::nullopt;
    }
    Frame out;
    if (f->extension == ".jpg" && !f->encoded.empty())
      out.jpeg = std::move(f->encoded);
    else if (!f->rgb.pixels.empty())
      out.rgb = ToRgb8(f->rgb);
    else
      throw CaptureError(spec_ + ": a frame in " + f->extension + ", which the preview does not show");
    return out;
  }
  std::string Name() const override { return spec_; }
  bool HoldsCamera() const override { return true; }

 private:
  std::string spec_;
  int width_;
  std::unique_ptr<FrameSource> source_;
};

double ClippedFraction(const GreyImage& grey) {
  if (grey.pixels.empty()) return 0;
  const size_t clipped = size_t(
      std::count_if(grey.pixels.begin(), grey.pixels.end(), [](uint8_t v) { return v >= kClippedCode; }));
  return double(clipped) / double(grey.pixels.size());
}

nlohmann::json DetectionsJson(const std::vector<TagDetection>& detections, const TagLayout& layout) {
  nlohmann::json tags = nlohmann::json::array();
  for (const TagDetection& d : detections) {
    nlohmann::json corners = nlohmann::json::array();
    for (const Eigen::Vector2d& c : d.corners) corners.push_back({c.x(), c.y()});
    tags.push_back({{"id", d.id},
                    {"corners", corners},
                    {"known", layout.tags && layout.tags->Find(d.id) != nullptr},
                    {"margin", d.margin}});
  }
  return tags;
}

// The verdict's line and numbers from a registration of the known tags;
// `projected`: where tags.json puts each used tag's corners under the pose.
void RegistrationVerdict(const GreyImage& grey, const std::vector<TagDetection>& known,
                         const TagLayout& layout, nlohmann::json* verdict,
                         std::map<int, nlohmann::json>* projected) {
  Camera camera = *layout.camera;
  if (camera.width != grey.width || camera.height != grey.height) {
    const double scale = double(grey.width) / camera.width;
    if (std::abs(camera.height * scale - grey.height) > 0.5) {
      (*verdict)["line"] = "camera.json is " + std::to_string(camera.width) + " x " +
                           std::to_string(camera.height) + ", the preview " + std::to_string(grey.width) +
                           " x " + std::to_string(grey.height) + ": another aspect, no verdict";
      return;
    }
    camera = ScaledCamera(camera, scale);
  }
  const Registration r = Register(known, *layout.tags, camera, RegistrationOptions{});
  for (const TagFit& fit : r.tags) {
    nlohmann::json corners = nlohmann::json::array();
    for (const Eigen::Vector2d& p : fit.projected) corners.push_back({p.x(), p.y()});
    (*projected)[fit.id] = corners;
  }
  const size_t used =
      size_t(std::count_if(r.tags.begin(), r.tags.end(), [](const TagFit& t) { return t.used; }));
  (*verdict)["tags_used"] = used;
  (*verdict)["rms_px"] = r.rms_px;
  (*verdict)["rotation_sigma_deg"] = r.rotation_sigma_deg;
  (*verdict)["position_sigma_mm"] = r.position_sigma_m * 1e3;
  if (std::optional<EdgeBlur> blur = MeasureEdgeBlur(grey, *layout.tags, r))
    (*verdict)["blur_px"] = blur->sigma_px;
  char line[200];
  const int n =
      std::snprintf(line, sizeof line, "%zu tag%s, registration expected within %.2g deg and %.2g mm", used,
                    used == 1 ? "" : "s", r.rotation_sigma_deg, r.position_sigma_m * 1e3);
  // The blur of the tags' edges, shown and not judged (no rule for it was chosen on rooms).
  if (verdict->contains("blur_px") && n > 0 && size_t(n) < sizeof line)
    std::snprintf(line + n, sizeof line - size_t(n), "; tag edges blurred %.2g px",
                  (*verdict)["blur_px"].get<double>());
  (*verdict)["line"] = line;
  (*verdict)["ok"] = r.reliable;
  // Registration says why it would not be reliable (too few tags, a poor fit).
  if (!r.reliable && !r.notes.empty()) (*verdict)["line"] = std::string(line) + "; " + r.notes.back();
}

}  // namespace

std::unique_ptr<PreviewInput> ReplayPreview(const std::filesystem::path& bundle, double fps) {
  return std::make_unique<ReplayInput>(bundle, fps);
}

std::unique_ptr<PreviewInput> DevicePreview(const std::string& spec, int width) {
  return std::make_unique<DeviceInput>(spec, width);
}

TagLayout ReadTagLayout(const std::filesystem::path& scene_dir) {
  TagLayout layout;
  Warnings warnings;
  if (std::filesystem::is_regular_file(scene_dir / "tags.json"))
    layout.tags = ParseTags(ReadTextFile(scene_dir / "tags.json", "tags.json"), "tags.json", &warnings);
  if (std::filesystem::is_regular_file(scene_dir / "camera.json"))
    layout.camera = ParseCamera(ReadTextFile(scene_dir / "camera.json", "camera.json"), "camera.json").camera;
  return layout;
}

nlohmann::json JudgeFrame(const GreyImage& grey, const std::vector<TagDetection>& detections,
                          const TagLayout& layout) {
  nlohmann::json verdict = {{"ok", false}, {"detected", detections.size()}};
  std::map<int, nlohmann::json> projected;
  const double clipped = ClippedFraction(grey);
  verdict["clipped_fraction"] = clipped;
  std::vector<TagDetection> known;
  for (const TagDetection& d : detections)
    if (layout.tags && layout.tags->Find(d.id)) known.push_back(d);
  verdict["known"] = known.size();
  if (!layout.tags || !layout.camera) {
    verdict["line"] = "the scene has no tags.json or camera.json: tags shown, no verdict";
  } else if (known.empty()) {
    verdict["line"] = detections.empty() ? "no tag in view"
                                         : std::to_string(detections.size()) +
                                               " tag(s) in view, none of them in the scene's tags.json";
  } else {
    try {
      RegistrationVerdict(grey, known, layout, &verdict, &projected);
    } catch (const std::exception& e) {
      verdict["line"] = std::string("registration failed: ") + e.what();
    }
  }
  if (clipped > kClippedFraction) {
    verdict["ok"] = false;
    char line[96];
    std::snprintf(line, sizeof line, "over-exposed: %.1f%% of the pixels clipped; ", 100 * clipped);
    verdict["line"] = line + verdict["line"].get<std::string>();
  }
  nlohmann::json tags = DetectionsJson(detections, layout);
  for (nlohmann::json& tag : tags)
    if (auto it = projected.find(tag["id"].get<int>()); it != projected.end()) tag["projected"] = it->second;
  return {{"tags", tags}, {"verdict", verdict}};
}

Preview::Preview(std::unique_ptr<PreviewInput> input, TagLayout layout)
    : input_(std::move(input)), layout_(std::move(layout)) {}

Preview::~Preview() { Stop(); }

void Preview::Start() {
  start_ = std::chrono::steady_clock::now();
  running_ = true;
  thread_ = std::thread([this] { Loop(); });
}

void Preview::Stop() {
  if (!running_.exchange(false)) return;
  changed_.notify_all();
  if (thread_.joinable()) thread_.join();
  input_->Close();
}

std::shared_ptr<const PreviewFrame> Preview::Latest() const {
  std::lock_guard lock(mutex_);
  return latest_;
}

std::shared_ptr<const PreviewFrame> Preview::WaitNewer(uint64_t sequence,
                                                       std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  changed_.wait_for(lock, timeout, [&] { return !running_ || (latest_ && latest_->sequence > sequence); });
  return latest_ && latest_->sequence > sequence ? latest_ : nullptr;
}

void Preview::Pause() {
  std::unique_lock lock(mutex_);
  paused_ = true;
  if (!input_->HoldsCamera()) return;
  changed_.wait(lock, [&] { return closed_ || !running_; });
}

void Preview::Resume() {
  std::lock_guard lock(mutex_);
  paused_ = false;
  changed_.notify_all();
}

void Preview::SetLayout(TagLayout layout) {
  std::lock_guard lock(mutex_);
  layout_ = std::move(layout);
}

std::string Preview::last_error() const {
  std::lock_guard lock(mutex_);
  return last_error_;
}

std::shared_ptr<const PreviewFrame> Preview::Process(PreviewInput::Frame frame) {
  auto out = std::make_shared<PreviewFrame>();
  out->source_frame = frame.source_frame;
  GreyImage grey;
  if (!frame.jpeg.empty()) {
    grey = DecodeJpegGrey(frame.jpeg, input_->Name());
    out->jpeg = std::move(frame.jpeg);
  } else {
    grey = GreyOf(frame.rgb);
    out->jpeg = EncodeJpeg(frame.rgb);
  }
  out->width = grey.width;
  out->height = grey.height;
  const auto t0 = std::chrono::steady_clock::now();
  TagLayout layout;
  {
    std::lock_guard lock(mutex_);
    layout = layout_;
  }
  TagDetectorOptions options;
  if (layout.tags) options.family = layout.tags->family;
  if (!detector_ || detector_->options().family != options.family)
    detector_ = std::make_unique<TagDetector>(options);
  const std::vector<TagDetection> detections = detector_->Detect(grey);
  out->tags = JudgeFrame(grey, detections, layout);
  const auto t1 = std::chrono::steady_clock::now();
  out->detect_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  out->time_s = std::chrono::duration<double>(t1 - start_).count();
  return out;
}

void Preview::Loop() {
  while (running_) {
    {
      std::unique_lock lock(mutex_);
      if (paused_ && input_->HoldsCamera()) {
        lock.unlock();
        input_->Close();
        lock.lock();
        closed_ = true;
        changed_.notify_all();
        changed_.wait(lock, [&] { return !paused_ || !running_; });
        closed_ = false;
        continue;
      }
    }
    try {
      std::optional<PreviewInput::Frame> frame = input_->Next(200);
      if (!frame) continue;
      std::shared_ptr<const PreviewFrame> shown = Process(std::move(*frame));
      std::lock_guard lock(mutex_);
      auto numbered = std::const_pointer_cast<PreviewFrame>(shown);
      numbered->sequence = latest_ ? latest_->sequence + 1 : 1;
      latest_ = shown;
      last_error_.clear();
      ++frames_;
      changed_.notify_all();
    } catch (const std::exception& e) {
      {
        std::lock_guard lock(mutex_);
        last_error_ = e.what();
      }
      input_->Close();
      std::unique_lock lock(mutex_);
      // A device that failed is opened again after a second (unplugged, busy).
      changed_.wait_for(lock, std::chrono::seconds(1), [&] { return !running_.load(); });
    }
  }
}

}  // namespace lumiere
