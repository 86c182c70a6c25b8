#include "capture/libcamera_source.h"

#include <libcamera/libcamera.h>
#include <sys/mman.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>

#include "capture/exposure_confirmation.h"
#include "capture/libcamera_module.h"
#include "capture/pixel_format.h"

namespace lumiere {

namespace lc = libcamera;

namespace {

// libcamera logs INFO and WARN lines to stderr (on a machine without its
// IPA modules, on every start); lumiere's own errors say what failed. Its
// log comes back when the user asks for it with libcamera's own variables.
// (logSetLevel matches exact category names only; its "*" pattern works
// only in LIBCAMERA_LOG_LEVELS, read when the library loads.)
void QuietLogging() {
  if (!std::getenv("LIBCAMERA_LOG_LEVELS") && !std::getenv("LIBCAMERA_LOG_FILE"))
    lc::logSetTarget(lc::LoggingTargetNone);
}

// The formats we can store, in order of preference, with their memory layout.
struct Candidate {
  lc::PixelFormat format;
  PackedLayout layout;
  bool jpeg;
};
const Candidate kCandidates[] = {
    {lc::formats::RGB888, PackedLayout::kBgr, false},     // DRM RGB888: B G R in memory
    {lc::formats::XRGB8888, PackedLayout::kBgrx, false},  // B G R X
    {lc::formats::BGR888, PackedLayout::kRgb, false},     // R G B
    {lc::formats::YUYV, PackedLayout::kYuyv, false},     {lc::formats::MJPEG, PackedLayout::kGrey, true},
};

std::unique_ptr<lc::CameraConfiguration> Generate(lc::Camera& camera) {
  // Not every pipeline offers every role (UVC cameras: viewfinder).
  for (lc::StreamRole role : {lc::StreamRole::StillCapture, lc::StreamRole::Viewfinder}) {
    const std::vector<lc::StreamRole> roles{role};
    if (auto config = camera.generateConfiguration(roles); config && !config->empty()) return config;
  }
  return nullptr;
}

// Turns auto-exposure off (the control changed in libcamera 0.5: AeEnable
// became ExposureTimeMode and AnalogueGainMode).
void ManualExposure(const lc::ControlInfoMap& info, lc::ControlList& list) {
#if LIBCAMERA_VERSION_MAJOR == 0 && LIBCAMERA_VERSION_MINOR < 5
  if (info.count(&lc::controls::AeEnable)) list.set(lc::controls::AeEnable, false);
#else
  if (info.count(&lc::controls::ExposureTimeMode))
    list.set(lc::controls::ExposureTimeMode, int32_t(lc::controls::ExposureTimeModeManual));
  if (info.count(&lc::controls::AnalogueGainMode))
    list.set(lc::controls::AnalogueGainMode, int32_t(lc::controls::AnalogueGainModeManual));
#endif
}

}  // namespace

std::vector<LibcameraCameraInfo> ListCameras() {
  QuietLogging();
  lc::CameraManager manager;
  if (manager.start() < 0) return {};
  std::vector<LibcameraCameraInfo> out;
  {
    const auto cameras = manager.cameras();
    for (const auto& camera : cameras) {
      LibcameraCameraInfo info;
      info.id = camera->id();
      info.model = camera->properties().get(lc::properties::Model).value_or("");
      if (auto config = Generate(*camera)) {
        const lc::StreamFormats& formats = config->at(0).formats();
        for (const lc::PixelFormat& f : formats.pixelformats()) {
          const lc::SizeRange range = formats.range(f);
          info.formats.push_back(f.toString() + " " + range.min.toString() + "-" + range.max.toString());
        }
      }
      for (const auto& [id, range] : camera->controls())
        info.controls.push_back(id->name() + " " + range.toString());
      out.push_back(std::move(info));
    }
  }  // every Camera reference is gone before the manager stops
  manager.stop();
  return out;
}

struct LibcameraSource::Impl {
  LibcameraOptions options;
  std::unique_ptr<lc::CameraManager> manager;
  std::shared_ptr<lc::Camera> camera;
  bool acquired = false;
  std::string id, model;
  std::unique_ptr<lc::CameraConfiguration> config;
  lc::Stream* stream = nullptr;
  Candidate format{};
  int width = 0, height = 0, stride = 0;
  std::unique_ptr<lc::FrameBufferAllocator> allocator;
  std::vector<std::unique_ptr<lc::Request>> requests;
  std::map<int, std::pair<void*, size_t>> mappings;  // dmabuf fd -> its mapping
  bool running = false;

  // Filled by the completion callback (libcamera's thread), drained by Next().
  std::mutex mutex;
  std::condition_variable ready;
  std::deque<lc::Request*> completed;
  bool disconnected = false;

  // Controls for the next request queued; what was last asked and confirmed.
  lc::ControlList pending;
  ExposureConfirmation confirmation;
  ExposureSettings asked;
  int metered = -1;  // frames seen while metering (no manual exposure); -1: not metering
  bool have_sequence = false;
  uint32_t last_sequence = 0;
  uint64_t dropped = 0;
  std::string ended;

  // Also when the constructor failed half-way: nothing stays acquired or mapped.
  ~Impl() {
    if (camera) {
      camera->requestCompleted.disconnect(this);
      camera->disconnected.disconnect(this);
    }
    requests.clear();
    for (const auto& [fd, mapping] : mappings) munmap(mapping.first, mapping.second);
    allocator.reset();
    if (acquired) camera->release();
    camera.reset();  // before the manager stops
    if (manager) manager->stop();
  }

  std::string Name() const { return "libcamera:" + id + (model.empty() ? "" : " (" + model + ")"); }
  [[noreturn]] void Fail(const std::string& what, int error,
                         CaptureFailure kind = CaptureFailure::kDevice) const {
    throw CaptureError(Name() + ": " + what + (error ? std::string(": ") + std::strerror(error) : ""), kind);
  }

  void OnRequestCompleted(lc::Request* request) {
    if (request->status() == lc::Request::RequestCancelled) return;  // stopping
    {
      std::lock_guard lock(mutex);
      completed.push_back(request);
    }
    ready.notify_one();
  }
  void OnDisconnected() {
    {
      std::lock_guard lock(mutex);
      disconnected = true;
    }
    ready.notify_one();
  }

  void CheckRange(const lc::ControlId& control, double value, const char* option) const {
    const auto& info = camera->controls();
    const auto it = info.find(&control);
    if (it == info.end())
      throw CaptureError(
          Name() + ": control not supported: " + control.name() + " (needed by " + option + ")",
          CaptureFailure::kRequest);
    const lc::ControlInfo& range = it->second;
    const bool is_int = control.type() == lc::ControlTypeInteger32;
    const double lo = is_int ? range.min().get<int32_t>() : range.min().get<float>();
    const double hi = is_int ? range.max().get<int32_t>() : range.max().get<float>();
    if (value < lo || value > hi)
      throw CaptureError(Name() + ": " + option + " " + std::to_string(value) + " is outside the camera's " +
                             control.name() + " range [" + std::to_string(lo) + ", " + std::to_string(hi) +
                             "]",
                         CaptureFailure::kRequest);
  }

  void MapBuffers() {
    std::map<int, size_t> extent;
    for (const auto& buffer : allocator->buffers(stream))
      for (const auto& plane : buffer->planes())
        extent[plane.fd.get()] =
            std::max<size_t>(extent[plane.fd.get()], size_t(plane.offset) + plane.length);
    for (const auto& [fd, length] : extent) {
      void* base = mmap(nullptr, length, PROT_READ, MAP_SHARED, fd, 0);
      if (base == MAP_FAILED) Fail("cannot map a frame buffer", errno);
      mappings[fd] = {base, length};
    }
  }

  CapturedFrame Convert(const lc::FrameBuffer& buffer) const {
    CapturedFrame f;
    const auto& plane = buffer.planes()[0];
    const auto& mapping = mappings.at(plane.fd.get());
    const auto* data = static_cast<const uint8_t*>(mapping.first) + plane.offset;
    const size_t used = std::min<size_t>(buffer.metadata().planes()[0].bytesused, plane.length);
    if (format.jpeg) {
      f.encoded.assign(reinterpret_cast<const char*>(data), used);
      f.extension = ".jpg";
    } else {
      f.rgb = PackedToRgb(format.layout, data, used, width, height, stride);
    }
    return f;
  }
};

LibcameraSource::LibcameraSource(const std::string& camera, const LibcameraOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  m.id = camera;
  QuietLogging();
  m.manager = std::make_unique<lc::CameraManager>();
  if (const int r = m.manager->start(); r < 0) m.Fail("the camera manager did not start", -r);
  const auto cameras = m.manager->cameras();
  std::string seen;
  for (const auto& c : cameras) seen += (seen.empty() ? "" : ", ") + c->id();
  char* end = nullptr;
  const long index = std::strtol(camera.c_str(), &end, 10);
  if (!camera.empty() && *end == 0) {
    if (index >= 0 && size_t(index) < cameras.size()) m.camera = cameras[size_t(index)];
  } else {
    m.camera = m.manager->get(camera);
  }
  if (!m.camera) {
    throw CaptureError(
        "libcamera:" + camera + ": no such camera: libcamera " + lc::CameraManager::version() + " sees " +
        std::to_string(cameras.size()) + " camera(s)" + (seen.empty() ? "" : " (" + seen + ")") +
        "; check the camera's cable and driver, and `lumiere devices`; a USB camera may also be "
        "reached as v4l2:/dev/videoN");
  }
  m.id = m.camera->id();
  m.model = m.camera->properties().get(lc::properties::Model).value_or("");
  if (const int r = m.camera->acquire(); r < 0)
    m.Fail(r == -EBUSY ? "the camera is busy: another program is using it (close it)"
                       : "cannot acquire the camera",
           r == -EBUSY ? 0 : -r);
  m.acquired = true;
  m.camera->requestCompleted.connect(&m, &Impl::OnRequestCompleted);
  m.camera->disconnected.connect(&m, &Impl::OnDisconnected);

  // Format: the first of ours that validate() keeps, then what it set.
  for (const Candidate& c : kCandidates) {
    auto config = Generate(*m.camera);
    if (!config) break;
    lc::StreamConfiguration& stream = config->at(0);
    stream.pixelFormat = c.format;
    stream.size = lc::Size(unsigned(options.width), unsigned(options.height));
    if (config->validate() == lc::CameraConfiguration::Invalid || config->at(0).pixelFormat != c.format)
      continue;
    m.config = std::move(config);
    m.format = c;
    break;
  }
  if (!m.config)
    throw CaptureError(
        m.Name() + ": unsupported format: it offers none of RGB888, XRGB8888, BGR888, YUYV, MJPEG",
        CaptureFailure::kRequest);
  if (const int r = m.camera->configure(m.config.get()); r < 0)
    m.Fail("the camera refused its configuration", -r);
  const lc::StreamConfiguration& configured = m.config->at(0);
  m.stream = configured.stream();
  m.width = int(configured.size.width);
  m.height = int(configured.size.height);
  m.stride = int(configured.stride);

  m.allocator = std::make_unique<lc::FrameBufferAllocator>(m.camera);
  if (const int r = m.allocator->allocate(m.stream); r < 0) m.Fail("cannot allocate frame buffers", -r);
  for (const auto& buffer : m.allocator->buffers(m.stream)) {
    auto request = m.camera->createRequest();
    if (!request || request->addBuffer(m.stream, buffer.get()) < 0)
      m.Fail("cannot create a capture request", 0);
    m.requests.push_back(std::move(request));
  }
  m.MapBuffers();
  m.pending = lc::ControlList(m.camera->controls());
}

LibcameraSource::~LibcameraSource() {
  try {
    Stop();
  } catch (...) {
  }
}

std::string LibcameraSource::Device() const { return impl_->Name(); }
std::string LibcameraSource::Ended() const { return impl_->ended; }
uint64_t LibcameraSource::Dropped() const { return impl_->dropped; }

ExposureSettings LibcameraSource::Configure(const ExposureSettings& settings) {
  Impl& m = *impl_;
  const lc::ControlInfoMap& info = m.camera->controls();
  // Lock what would change between frames: white balance and focus always;
  // exposure either as asked or, without --exposure-us, once metered.
  if (info.count(&lc::controls::AfMode))
    m.pending.set(lc::controls::AfMode, int32_t(lc::controls::AfModeManual));
  if (settings.exposure_us) {
    m.CheckRange(lc::controls::ExposureTime, *settings.exposure_us, "--exposure-us");
    ManualExposure(info, m.pending);
    m.pending.set(lc::controls::ExposureTime, int32_t(*settings.exposure_us + 0.5));
    if (info.count(&lc::controls::AwbEnable)) m.pending.set(lc::controls::AwbEnable, false);
    m.metered = -1;
  } else if (!m.running) {
    m.metered = 0;  // auto-exposure and white balance run for the first frames, then are locked
  }
  if (settings.gain) {
    m.CheckRange(lc::controls::AnalogueGain, *settings.gain, "--gain");
    m.pending.set(lc::controls::AnalogueGain, float(*settings.gain));
  }
  m.asked = settings;
  // Frames count once their metadata shows the change. Before the stream
  // starts the controls go with Start(), and the first frames show them.
  m.confirmation = ExposureConfirmation(m.options.confirm_frames);
  m.confirmation.Expect(settings.exposure_us, settings.gain);
  return settings;
}

void LibcameraSource::Start() {
  Impl& m = *impl_;
  if (m.running) return;
  lc::ControlList controls = std::move(m.pending);
  m.pending = lc::ControlList(m.camera->controls());
  if (const int r = m.camera->start(&controls); r < 0) m.Fail("cannot start the camera", -r);
  m.running = true;
  for (auto& request : m.requests)
    if (const int r = m.camera->queueRequest(request.get()); r < 0) m.Fail("cannot queue a request", -r);
}

std::optional<CapturedFrame> LibcameraSource::Next(int timeout_ms) {
  Impl& m = *impl_;
  if (!m.running) return std::nullopt;
  for (;;) {
    lc::Request* request = nullptr;
    {
      std::unique_lock lock(m.mutex);
      if (!m.ready.wait_for(lock, std::chrono::milliseconds(timeout_ms),
                            [&] { return !m.completed.empty() || m.disconnected; }))
        throw CaptureError(m.Name() + ": no frame within " + std::to_string(timeout_ms) +
                           " ms (the camera stopped delivering: check it, or raise --timeout-ms)");
      if (m.disconnected && m.completed.empty()) {
        m.ended = "the camera was disconnected";
        m.running = false;
        return std::nullopt;
      }
      request = m.completed.front();
      m.completed.pop_front();
    }
    const lc::FrameBuffer* buffer = request->findBuffer(m.stream);
    const lc::FrameMetadata& md = buffer->metadata();
    if (m.have_sequence && md.sequence > m.last_sequence + 1) m.dropped += md.sequence - m.last_sequence - 1;
    m.have_sequence = true;
    m.last_sequence = md.sequence;
    const lc::ControlList& meta = request->metadata();
    const auto exposure = meta.get(lc::controls::ExposureTime);
    const auto gain = meta.get(lc::controls::AnalogueGain);
    const auto sensor_time = meta.get(lc::controls::SensorTimestamp);
    std::optional<CapturedFrame> frame;
    const bool good = md.status == lc::FrameMetadata::FrameSuccess;
    if (m.metered >= 0) {
      // Metering: once auto-exposure has run for its frames, lock what it chose.
      if (++m.metered >= m.options.meter_frames) {
        ManualExposure(m.camera->controls(), m.pending);
        if (exposure) m.pending.set(lc::controls::ExposureTime, *exposure);
        if (gain) m.pending.set(lc::controls::AnalogueGain, *gain);
        if (m.camera->controls().count(&lc::controls::AwbEnable)) {
          m.pending.set(lc::controls::AwbEnable, false);
          if (const auto gains = meta.get(lc::controls::ColourGains))
            m.pending.set(lc::controls::ColourGains, *gains);
        }
        m.confirmation.Expect(exposure ? std::optional<double>(*exposure) : std::nullopt,
                              gain ? std::optional<double>(*gain) : std::nullopt);
        m.metered = -1;
      }
    } else {
      const bool confirmed = m.confirmation.Confirms(
          exposure ? std::optional<double>(*exposure) : std::nullopt,
          gain ? std::optional<double>(*gain) : std::nullopt, m.options.fallback_frames);
      if (good && confirmed) {
        frame = m.Convert(*buffer);
        frame->sequence = md.sequence;
        frame->timestamp_s = double(sensor_time ? *sensor_time : int64_t(md.timestamp)) * 1e-9;
        if (exposure)
          frame->exposure_time_s = *exposure * 1e-6;
        else if (m.asked.exposure_us)
          frame->exposure_time_s = *m.asked.exposure_us * 1e-6;
        if (gain)
          frame->analog_gain = *gain;
        else if (m.asked.gain)
          frame->analog_gain = *m.asked.gain;
      }
    }
    if (!good) ++m.dropped;  // flagged by the pipeline: not a measurement
    // Back into the ring, with whatever controls are pending.
    request->reuse(lc::Request::ReuseBuffers);
    request->controls().merge(m.pending);
    m.pending.clear();
    if (const int r = m.camera->queueRequest(request); r < 0) m.Fail("cannot queue a request", -r);
    if (m.confirmation.GaveUp())
      throw CaptureError(m.Name() + ": the camera did not apply the exposure (" +
                         m.confirmation.Describe(exposure ? std::optional<double>(*exposure) : std::nullopt,
                                                 gain ? std::optional<double>(*gain) : std::nullopt) +
                         "); a frame duration limit may cap it");
    if (frame) return frame;
  }
}

void LibcameraSource::Stop() {
  Impl& m = *impl_;
  if (!m.running) return;
  m.running = false;
  m.camera->stop();  // cancels what is queued; no callback after it returns
  std::lock_guard lock(m.mutex);
  m.completed.clear();
}

// The module's table (libcamera_module.h): no exception leaves these.
namespace {

std::string Version() { return lc::CameraManager::version(); }

bool List(std::vector<LibcameraCameraInfo>* out, std::string* error) {
  try {
    *out = ListCameras();
    return true;
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
}

FrameSource* Open(const std::string& camera, const LibcameraOptions& options, std::string* error, int* code) {
  try {
    return new LibcameraSource(camera, options);
  } catch (const CaptureError& e) {
    *error = e.what(), *code = int(e.kind());
  } catch (const std::exception& e) {
    *error = e.what(), *code = int(CaptureFailure::kDevice);
  }
  return nullptr;
}

const camera_module::Table kTable = {camera_module::kAbiVersion, &Version, &List, &Open};

}  // namespace
}  // namespace lumiere

extern "C" __attribute__((visibility("default"))) const void* lumiere_libcamera_table() {
  return &lumiere::kTable;
}
