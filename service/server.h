// `lumiere serve`: the HTTP service (cpp-httplib, docs/appliance.md) over the
// preview (service/preview.h), the captures (service/jobs.h) and what the
// data folder keeps (service/store.h). docs/api.md lists every endpoint.
#pragma once
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace lumiere {

struct ServiceOptions {
  std::string source;           // v4l2:/dev/videoN, libcamera:N, replay:BUNDLE
  std::filesystem::path scene;  // a scene folder imported at the start (optional)
  std::filesystem::path data;   // the data folder
  std::string listen = "127.0.0.1:8080";
  std::filesystem::path token_file;  // default DATA/token (when not on loopback)
  std::vector<std::string> hosts;    // names the Host header may carry besides the listen address
  std::filesystem::path tls_cert, tls_key;
  uint64_t keep_free = 0;            // bytes
  int width = 640;                   // asked of a camera
  double preview_fps = 20;           // the replay preview's pace
  std::filesystem::path executable;  // this program (the recovery worker)
  double max_memory_gib = 4;
};

// The limits on what clients send (docs/appliance.md).
inline constexpr size_t kMaxJsonBody = 64 * 1024;
inline constexpr uint64_t kMaxSceneUpload = uint64_t(256) << 20;
inline constexpr size_t kMaxSceneEntries = 10000;
inline constexpr int kMaxStreams = 32;  // MJPEG and event streams at once
inline constexpr int kThreads = 64;     // connections served at once
inline constexpr int kReadTimeoutS = 15;
inline constexpr int kWriteTimeoutS = 15;
inline constexpr int kStopSeconds = 3;  // what connections get to end after SIGTERM

// What the service says once it listens, for the command line to print.
struct ServiceStarted {
  std::string url;
  int port = 0;
  std::string token;  // set when a token file was created just now
  std::filesystem::path token_file;
  int scene_version = 0;
};

// Runs until `stop` returns true (checked every 100 ms): then cancels the
// running job, closes every connection and returns. Throws InputError for
// bad options and std::runtime_error when it cannot listen.
void RunService(const ServiceOptions& options, const std::function<bool()>& stop,
                const std::function<void(const ServiceStarted&)>& started);

}  // namespace lumiere
