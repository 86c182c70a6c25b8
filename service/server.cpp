#include "service/server.h"

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <thread>

#include "capture/devices.h"
#include "cli/build_info.h"
#include "core/base/error.h"
#include "core/base/json_field.h"
#include "service/context.h"
#include "service/http.h"
#include "service/web_assets.h"

namespace lumiere {
namespace service {

void SendJson(httplib::Response& res, int status, const nlohmann::json& body) {
  res.status = status;
  res.set_content(ToJsonText(body, 1) + "\n", "application/json");
}

void SendError(httplib::Response& res, int status, const std::string& message) {
  SendJson(res, status, {{"error", message}, {"status", status}});
}

httplib::Server::HandlerWithContentReader WithBody(BodyHandler handler) {
  return [handler](const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& read) {
    std::string body;
    if (req.has_header("Content-Length") && req.get_header_value("Content-Length") != "0")
      read([&](const char* data, size_t n) {
        body.append(data, n);
        return body.size() <= kMaxJsonBody;
      });
    handler(req, body, res);
  };
}

bool TakeStream(Context& c) {
  if (++c.streams > kMaxStreams) {
    --c.streams;
    return false;
  }
  return true;
}

namespace {

// On every response, the refusals of the HTTP library's own parser too.
void SetSafetyHeaders(httplib::Response& res) {
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("X-Frame-Options", "SAMEORIGIN");
  res.set_header("Referrer-Policy", "no-referrer");
  res.set_header("Cache-Control", "no-store");
}

bool ChangesState(const std::string& method) {
  return method != "GET" && method != "HEAD" && method != "OPTIONS";
}

// Every request, before its route: the Host, the size of what it sends, the
// Origin of a state change, the token. Handled: refused (the response set).
httplib::Server::HandlerResponse Guard(Context& c, const httplib::Request& req, httplib::Response& res) {
  using R = httplib::Server::HandlerResponse;
  SetSafetyHeaders(res);
  if (!c.access.HostAllowed(req.get_header_value("Host"))) {
    SendError(
        res, 403,
        "Host '" + req.get_header_value("Host") + "' is not this service's (start it with --host NAME)");
    return R::Handled;
  }
  const bool upload = req.method == "PUT" && req.path == "/api/scene";
  const uint64_t limit = upload ? kMaxSceneUpload : kMaxJsonBody;
  // A chunked body would pass a Content-Length check (the chunks win):
  // only the scene upload, which counts what it reads, may send one.
  if (req.has_header("Transfer-Encoding") && !upload) {
    SendError(res, 411, "a body needs a Content-Length (chunked bodies: PUT /api/scene only)");
    return R::Handled;
  }
  if (req.has_header("Content-Length")) {
    const std::string length = req.get_header_value("Content-Length");
    if (length.empty() || length.size() > 18 || length.find_first_not_of("0123456789") != std::string::npos) {
      SendError(res, 400, "Content-Length: expected a number of bytes, got '" + length + "'");
      return R::Handled;
    }
    if (std::stoull(length) > limit) {
      SendError(res, 413, "the body is over " + std::to_string(limit / 1024) + " KiB");
      return R::Handled;
    }
  }
  // Several ranges of one file: the library would send each as often as it
  // is named (800 times the file for a 7 KB request), so the whole file is
  // sent once instead, as a server may (RFC 9110, 14.2). The request is the
  // library's own object, handed over as const.
  if (req.ranges.size() > 1) const_cast<httplib::Request&>(req).ranges.clear();
  if (ChangesState(req.method) &&
      !c.access.OriginAllowed(req.get_header_value("Origin"), req.get_header_value("Host"))) {
    SendError(res, 403,
              "Origin '" + req.get_header_value("Origin") + "' may not change this service's state");
    return R::Handled;
  }
  const bool open = req.path.rfind("/api/", 0) != 0 || (req.method == "POST" && req.path == "/api/session");
  if (!open && !c.access.Authorised(req.get_header_value("Authorization"), req.get_header_value("Cookie"))) {
    SendJson(res, 401,
             {{"error", "a token is needed: POST /api/session {\"token\": ...} or Authorization: Bearer"},
              {"status", 401},
              {"login", true}});
    return R::Handled;
  }
  return R::Unhandled;
}

void AddStaticRoutes(httplib::Server& server, Context& c) {
  for (const WebAsset& asset : WebAssets()) {
    const std::string path = asset.path == std::string("/index.html") ? "/" : asset.path;
    server.Get(path, [asset](const httplib::Request&, httplib::Response& res) {
      res.set_header("Content-Security-Policy",
                     "default-src 'self'; img-src 'self' data: blob:; style-src 'self'; frame-src 'self'; "
                     "object-src 'none'; base-uri 'none'; form-action 'self'");
      res.set_content(std::string(asset.body), asset.type);
    });
  }
  server.Post("/api/session",
              WithBody([&c](const httplib::Request&, const std::string& text, httplib::Response& res) {
                std::string token;
                try {
                  const nlohmann::json body = ParseJson(text, "the request body");
                  token = JsonField(body, "the request body")["token"].String();
                } catch (const InputError& e) {
                  return SendError(res, 400, e.what());
                }
                if (!c.access.token_required()) return SendJson(res, 200, {{"token_required", false}});
                const std::optional<std::string> session = c.access.Login(token);
                if (!session) return SendError(res, 401, "the token is not this service's");
                res.set_header("Set-Cookie", std::string(Access::kCookie) + "=" + *session +
                                                 "; Path=/; HttpOnly; SameSite=Strict" +
                                                 (c.tls ? "; Secure" : ""));
                SendJson(res, 200, {{"token_required", true}, {"session", "started"}});
              }));
}

nlohmann::json StatusJson(Context& c) {
  const std::shared_ptr<const PreviewFrame> latest = c.preview.Latest();
  nlohmann::json preview = {{"input", c.preview.InputName()}, {"frames", c.preview.frames()}};
  if (latest) preview["size"] = {latest->width, latest->height};
  if (!c.preview.last_error().empty()) preview["error"] = c.preview.last_error();
  const std::optional<std::string> running = c.jobs.Running();
  return {{"service", "lumiere"},
          {"version", Version()},
          {"source", c.options.source},
          {"scene_version", c.store.LatestScene()},
          {"busy", running.has_value()},
          {"running", running ? nlohmann::json(*running) : nlohmann::json(nullptr)},
          {"preview", preview},
          {"token_required", c.access.token_required()},
          {"controls", c.preview.HoldsCamera() ? nlohmann::json::array({"exposure_us", "gain", "bracket"})
                                               : nlohmann::json::array()},
          {"free_bytes", c.store.FreeBytes()}};
}

void AddPreviewRoutes(httplib::Server& server, Context& c) {
  server.Get("/api/status",
             [&c](const httplib::Request&, httplib::Response& res) { SendJson(res, 200, StatusJson(c)); });
  server.Get("/api/snapshot.jpg", [&c](const httplib::Request&, httplib::Response& res) {
    // The newest frame, or the first within 2 s.
    const std::shared_ptr<const PreviewFrame> frame = c.preview.WaitNewer(0, std::chrono::seconds(2));
    if (!frame)
      return SendError(res, 503,
                       "no preview frame yet" +
                           (c.preview.last_error().empty() ? std::string() : ": " + c.preview.last_error()));
    res.set_header("X-Frame-Sequence", std::to_string(frame->sequence));
    res.set_content(frame->jpeg, "image/jpeg");
  });
  server.Get("/api/tags", [&c](const httplib::Request&, httplib::Response& res) {
    const std::shared_ptr<const PreviewFrame> frame = c.preview.WaitNewer(0, std::chrono::seconds(2));
    if (!frame) return SendError(res, 503, "no preview frame yet");
    nlohmann::json body = frame->tags;
    body["sequence"] = frame->sequence;
    body["size"] = {frame->width, frame->height};
    body["detect_ms"] = frame->detect_ms;
    if (frame->source_frame >= 0) body["source_frame"] = frame->source_frame;
    SendJson(res, 200, body);
  });
  server.Get("/api/preview.mjpg", [&c](const httplib::Request&, httplib::Response& res) {
    if (!TakeStream(c))
      return SendError(res, 503, "too many streams at once (" + std::to_string(kMaxStreams) + ")");
    auto seen = std::make_shared<uint64_t>(0);
    res.set_chunked_content_provider(
        "multipart/x-mixed-replace; boundary=lumiereframe",
        [&c, seen](size_t, httplib::DataSink& sink) {
          while (!c.stopping) {
            std::shared_ptr<const PreviewFrame> frame =
                c.preview.WaitNewer(*seen, std::chrono::milliseconds(500));
            if (!sink.is_writable()) return false;  // the viewer has gone (no frame came meanwhile)
            if (!frame) continue;
            *seen = frame->sequence;
            const std::string head = "--lumiereframe\r\nContent-Type: image/jpeg\r\nContent-Length: " +
                                     std::to_string(frame->jpeg.size()) + "\r\n\r\n";
            return sink.write(head.data(), head.size()) &&
                   sink.write(frame->jpeg.data(), frame->jpeg.size()) && sink.write("\r\n", 2);
          }
          return false;
        },
        [&c](bool) { --c.streams; });
  });
}

void Configure(httplib::Server& server, Context& c) {
  server.new_task_queue = [] { return new httplib::ThreadPool(kThreads); };
  server.set_read_timeout(kReadTimeoutS, 0);
  server.set_write_timeout(kWriteTimeoutS, 0);
  server.set_keep_alive_timeout(5);
  server.set_keep_alive_max_count(1000);
  server.set_payload_max_length(kMaxSceneUpload);
  server.set_pre_routing_handler(
      [&c](const httplib::Request& req, httplib::Response& res) { return Guard(c, req, res); });
  server.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr e) {
    try {
      std::rethrow_exception(e);
    } catch (const InputError& error) {
      SendError(res, 400, error.what());
    } catch (const std::exception& error) {
      SendError(res, 500, error.what());
    } catch (...) {
      SendError(res, 500, "an unknown error");
    }
  });
  // What the library refuses itself, before any route (and unknown paths).
  server.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.has_header("X-Content-Type-Options")) SetSafetyHeaders(res);
    if (!res.body.empty()) return;
    switch (res.status) {
      case 404:
        return SendError(res, 404, "no such resource: " + req.method + " " + req.path);
      case 400:
        return SendError(res, 400,
                         "a malformed request (its request line, a header, or a body with no length)");
      case 413:
        return SendError(res, 413, "the request is too large");
      case 414:
        return SendError(res, 414, "the request's path is over 8 KiB");
      case 416:
        return SendError(res, 416, "the range is not within the file");
      default:
        return SendError(res, res.status, "refused (HTTP " + std::to_string(res.status) + ")");
    }
  });
}

std::pair<std::string, int> SplitListen(const std::string& listen) {
  const size_t colon = listen.rfind(':');
  if (colon == std::string::npos || colon + 1 == listen.size())
    throw InputError("--listen", "", "expected HOST:PORT (e.g. 127.0.0.1:8080), got '" + listen + "'");
  std::string host = listen.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  const std::string port = listen.substr(colon + 1);
  if (port.find_first_not_of("0123456789") != std::string::npos || port.size() > 5 || std::stoi(port) > 65535)
    throw InputError("--listen", "", "'" + port + "' is not a port (0-65535; 0: any free one)");
  return {host, std::stoi(port)};
}

}  // namespace
}  // namespace service

void RunService(const ServiceOptions& options, const std::function<bool()>& stop,
                const std::function<void(const ServiceStarted&)>& started) {
  using namespace service;
  // A worker that has gone makes a write to its stdin fail with EPIPE, not a signal.
  std::signal(SIGPIPE, SIG_IGN);
  const auto [host, port] = SplitListen(options.listen);
  if (options.tls_cert.empty() != options.tls_key.empty())
    throw InputError("--tls-cert and --tls-key", "", "give both, or neither");
  std::filesystem::create_directories(options.data);
  ServiceStarted said;
  std::string token;
  // The names the Host header may carry: the loopback names (Access), --host,
  // the address listened on when it is one, and this machine's name (with
  // .local, as mDNS announces it).
  ServiceOptions named = options;
  if (host != "0.0.0.0" && host != "::" && !host.empty()) named.hosts.push_back(host);
  char machine[256] = {};
  if (::gethostname(machine, sizeof machine - 1) == 0 && machine[0]) {
    named.hosts.push_back(machine);
    named.hosts.push_back(std::string(machine) + ".local");
  }
  if (!IsLoopback(host)) {
    said.token_file = options.token_file.empty() ? options.data / "token" : options.token_file;
    bool created = false;
    token = ReadOrCreateToken(said.token_file, &created);
    if (created) said.token = token;
  }
  const bool replay = options.source.rfind("replay:", 0) == 0;
  // A camera that is absent or busy now is opened again every second (the
  // preview says why meanwhile); a spec of no known form is a usage error.
  CheckSourceSpec(options.source);
  std::unique_ptr<PreviewInput> input = replay ? ReplayPreview(options.source.substr(7), options.preview_fps)
                                               : DevicePreview(options.source, options.width);
  Context c(named, std::move(input), TagLayout{}, token);
  if (!options.scene.empty()) c.store.AddScene(options.scene, /*move=*/false, /*same_as_latest=*/true);
  said.scene_version = c.store.LatestScene();
  if (said.scene_version > 0) c.preview.SetLayout(ReadTagLayout(c.store.SceneDir(said.scene_version)));

  std::unique_ptr<httplib::Server> server;
  if (!options.tls_cert.empty()) {
    server = std::make_unique<httplib::SSLServer>(options.tls_cert.c_str(), options.tls_key.c_str());
    if (!server->is_valid())
      throw InputError("--tls-cert / --tls-key", "", "cannot load " + options.tls_cert.string());
    c.tls = true;
  } else {
    server = std::make_unique<httplib::Server>();
  }
  Configure(*server, c);
  AddStaticRoutes(*server, c);
  AddPreviewRoutes(*server, c);
  AddCaptureRoutes(*server, c);
  AddSceneRoutes(*server, c);
  AddCalibrationRoutes(*server, c);
  said.port = port == 0 ? server->bind_to_any_port(host) : (server->bind_to_port(host, port) ? port : -1);
  if (said.port < 0)
    throw std::runtime_error("--listen " + options.listen + ": cannot listen there (in use?)");
  const std::string shown_host = host.find(':') != std::string::npos ? "[" + host + "]" : host;
  said.url =
      std::string(c.tls ? "https" : "http") + "://" + shown_host + ":" + std::to_string(said.port) + "/";
  c.jobs.Warm();
  c.preview.Start();
  std::atomic<bool> closed{false};
  std::thread listener([&] {
    server->listen_after_bind();
    closed = true;
  });
  started(said);
  while (!stop()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  c.stopping = true;  // the streams end at their next frame or event
  c.jobs.Shutdown();
  server->stop();
  // A client that trickles its request holds its connection's thread until
  // the request is whole or a read times out (kReadTimeoutS without a byte):
  // such connections get kStopSeconds, then the process ends with them (every
  // record and output is whole by now: the job has ended).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(kStopSeconds);
  while (!closed && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  c.preview.Stop();
  if (!closed) {
    std::fprintf(stdout, "lumiere serve: stopped, cutting connections still sending their request\n");
    std::fflush(stdout);
    ::_exit(0);
  }
  listener.join();
}

}  // namespace lumiere
