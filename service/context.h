// What the service's routes share (service/server.cpp, service/routes.cpp):
// not a public interface.
#pragma once
#include <atomic>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

#include "service/access.h"
#include "service/http.h"
#include "service/jobs.h"
#include "service/preview.h"
#include "service/server.h"
#include "service/store.h"

namespace lumiere::service {

struct Context {
  Context(const ServiceOptions& o, std::unique_ptr<PreviewInput> input, TagLayout layout, std::string token)
      : options(o),
        store(o.data),
        preview(std::move(input), std::move(layout)),
        jobs(store, preview,
             JobSettings{o.source, o.width, o.executable, o.keep_free, o.max_memory_gib,
                         std::chrono::seconds(10)}),
        access(std::move(token), o.hosts) {}
  const ServiceOptions& options;
  Store store;
  Preview preview;
  Jobs jobs;
  Access access;
  std::atomic<bool> stopping{false};
  std::atomic<int> streams{0};
  std::mutex exports;      // one export at a time
  std::mutex scenes;       // one upload at a time
  std::mutex calibrating;  // the calibration's views and its run
  bool tls = false;
};

void SendJson(httplib::Response& res, int status, const nlohmann::json& body);
// {"error": message, "status": status}
void SendError(httplib::Response& res, int status, const std::string& message);
// A route's handler given the request's body, read here (Guard has checked
// its length against kMaxJsonBody) rather than by the library: a POST with
// no body and no Content-Length (curl -X POST) has an empty body, and a JSON
// body sent with a form's Content-Type (curl -d) is read whole all the same.
using BodyHandler = std::function<void(const httplib::Request&, const std::string& body, httplib::Response&)>;
httplib::Server::HandlerWithContentReader WithBody(BodyHandler handler);

// A staging folder of the service's, removed however its scope ends.
struct RemovedOnExit {
  std::filesystem::path dir;
  ~RemovedOnExit() {
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  }
};

// A stream's slot (kMaxStreams at once); false when all are taken.
bool TakeStream(Context& c);

void AddCaptureRoutes(httplib::Server& server, Context& c);
void AddSceneRoutes(httplib::Server& server, Context& c);
void AddCalibrationRoutes(httplib::Server& server, Context& c);

}  // namespace lumiere::service
