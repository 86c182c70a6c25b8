// The captures' and the scene's routes (docs/api.md).
#include <fstream>

#include "core/base/error.h"
#include "core/base/output_folder.h"
#include "core/base/text_file.h"
#include "core/io/bundle.h"
#include "pipeline/export.h"
#include "service/archive.h"
#include "service/context.h"
#include "service/http.h"

namespace lumiere::service {
namespace {

namespace fs = std::filesystem;

std::string ContentType(const fs::path& file) {
  static const std::map<std::string, std::string> types = {{".json", "application/json"},
                                                           {".html", "text/html; charset=utf-8"},
                                                           {".png", "image/png"},
                                                           {".jpg", "image/jpeg"},
                                                           {".exr", "image/x-exr"},
                                                           {".svg", "image/svg+xml"},
                                                           {".gltf", "model/gltf+json"},
                                                           {".glb", "model/gltf-binary"},
                                                           {".bin", "application/octet-stream"},
                                                           {".csv", "text/csv"},
                                                           {".txt", "text/plain; charset=utf-8"},
                                                           {".obj", "text/plain; charset=utf-8"},
                                                           {".mtl", "text/plain; charset=utf-8"},
                                                           {".zip", "application/zip"},
                                                           {".log", "text/plain; charset=utf-8"}};
  const auto it = types.find(file.extension().string());
  return it == types.end() ? "application/octet-stream" : it->second;
}

// The capture a route's first group names, or a 404 (with the response set).
std::optional<nlohmann::json> CaptureOf(Context& c, const httplib::Request& req, httplib::Response& res) {
  const std::string id = req.matches[1];
  std::optional<nlohmann::json> record = IsCaptureId(id) ? c.jobs.Status(id) : std::nullopt;
  if (!record) SendError(res, 404, "no capture '" + id + "'");
  return record;
}

// A file under `root` that `name` names, with no link on the way; nullopt
// when there is none (or it tries to leave `root`).
std::optional<fs::path> FileUnder(const fs::path& root, const std::string& name) {
  if (!IsSafeRelativePath(name) || name.back() == '/') return std::nullopt;
  fs::path at = root;
  std::error_code error;
  for (const fs::path& part : fs::path(name)) {
    at /= part;
    if (fs::is_symlink(at, error)) return std::nullopt;
  }
  if (!fs::is_regular_file(at, error)) return std::nullopt;
  return at;
}

void SendFile(httplib::Response& res, const fs::path& file, const std::string& download_name = "") {
  auto in = std::make_shared<std::ifstream>(file, std::ios::binary);
  const uintmax_t size = fs::file_size(file);
  if (!download_name.empty())
    res.set_header("Content-Disposition", "attachment; filename=\"" + download_name + "\"");
  res.set_content_provider(size_t(size), ContentType(file),
                           [in](size_t offset, size_t length, httplib::DataSink& sink) {
                             char buffer[1 << 16];
                             in->seekg(std::streamoff(offset));
                             const size_t n = std::min(length, sizeof buffer);
                             in->read(buffer, std::streamsize(n));
                             return in->gcount() > 0 && sink.write(buffer, size_t(in->gcount()));
                           });
}

nlohmann::json Listing(Context& c) {
  nlohmann::json list = nlohmann::json::array();
  for (const nlohmann::json& stored : c.store.Records()) {
    const std::string id = stored.value("id", "");
    const nlohmann::json r = c.jobs.Status(id).value_or(stored);
    nlohmann::json item = {{"id", id},
                           {"created", r.value("created", "")},
                           {"state", r.value("state", "")},
                           {"stage", r.value("stage", "")},
                           {"scene_version", r.value("scene_version", 0)}};
    if (r.contains("error")) item["error"] = r["error"];
    if (r.contains("result")) item["objects"] = r["result"]["objects"].size();
    list.push_back(item);
  }
  return {{"captures", list}};
}

// The export a capture's recovery makes in `format`, made once and kept.
fs::path ExportOf(Context& c, const std::string& id, const std::string& format) {
  std::lock_guard lock(c.exports);
  const fs::path dir = c.store.CaptureDir(id);
  const fs::path exports = dir / "export";
  const fs::path zip = exports / (id + "-" + format + ".zip");
  const bool single = format == "gltf" || format == "glb";  // one file; the others are zipped
  const fs::path gltf = exports / (id + "." + format);
  if (single && fs::is_regular_file(gltf)) return gltf;
  if (!single && fs::is_regular_file(zip)) return zip;
  ExportRequest request;  // Export makes the folder of its output (and the staging below, its parent)
  request.dir = dir / "out";
  request.bundle = (dir / "bundle").string();
  request.format = ExportFormatNamed(format);
  if (single) {
    request.out = gltf;
    Export(request);
    return gltf;
  }
  const fs::path staging = exports / (".staging-" + format);
  fs::remove_all(staging);
  fs::create_directories(staging);
  request.out = format == "maps" ? staging / "maps" : staging / (id + ".obj");
  const ExportResult result = Export(request);
  std::vector<std::pair<std::string, fs::path>> files;
  for (const std::string& written : result.written)
    if (fs::path(written).filename() != kOutputMarker)
      files.emplace_back(fs::relative(written, staging).generic_string(), written);
  WriteZip(files, zip);
  fs::remove_all(staging);
  return zip;
}

void AddCaptureReads(httplib::Server& server, Context& c) {
  server.Get("/api/captures",
             [&c](const httplib::Request&, httplib::Response& res) { SendJson(res, 200, Listing(c)); });
  server.Get(R"(/api/captures/([^/]+))", [&c](const httplib::Request& req, httplib::Response& res) {
    if (std::optional<nlohmann::json> r = CaptureOf(c, req, res)) SendJson(res, 200, *r);
  });
  server.Get(R"(/api/captures/([^/]+)/files/(.+))", [&c](const httplib::Request& req,
                                                         httplib::Response& res) {
    std::optional<nlohmann::json> r = CaptureOf(c, req, res);
    if (!r) return;
    const std::string name = req.matches[2];
    const fs::path dir = c.store.CaptureDir((*r)["id"]);
    std::optional<fs::path> file =
        name == "recover.log" ? FileUnder(dir, name) : FileUnder(dir / "out", name);
    if (!file)
      return SendError(res, 404, "capture " + (*r)["id"].get<std::string>() + " has no file '" + name + "'");
    SendFile(res, *file);
  });
  server.Get(R"(/api/captures/([^/]+)/export)", [&c](const httplib::Request& req, httplib::Response& res) {
    std::optional<nlohmann::json> r = CaptureOf(c, req, res);
    if (!r) return;
    const std::string format = req.get_param_value("format");
    if (format != "gltf" && format != "glb" && format != "obj" && format != "maps")
      return SendError(res, 400, "format: expected gltf, glb, obj or maps, got '" + format + "'");
    if ((*r).value("state", "") != kDone)
      return SendError(res, 409,
                       "capture " + (*r)["id"].get<std::string>() + " has no recovery to export (it is " +
                           (*r).value("state", "") + ")");
    const fs::path file = ExportOf(c, (*r)["id"], format);
    SendFile(res, file, file.filename().string());
  });
  server.Get(R"(/api/captures/([^/]+)/events)", [&c](const httplib::Request& req, httplib::Response& res) {
    std::optional<nlohmann::json> r = CaptureOf(c, req, res);
    if (!r) return;
    if (!TakeStream(c)) return SendError(res, 503, "too many streams at once");
    const std::string id = (*r)["id"];
    auto sent = std::make_shared<std::string>();
    auto version = std::make_shared<uint64_t>(~uint64_t(0));
    res.set_header("X-Accel-Buffering", "no");
    res.set_chunked_content_provider(
        "text/event-stream",
        [&c, id, sent, version](size_t, httplib::DataSink& sink) {
          while (!c.stopping) {
            const uint64_t now = c.jobs.WaitChange(*version, std::chrono::seconds(15));
            *version = now;
            std::optional<nlohmann::json> state = c.jobs.Status(id);
            if (!state) return false;  // deleted
            const std::string text = ToJsonText(*state, -1);
            if (text == *sent) {
              static const char kBeat[] = ": still here\n\n";
              if (!sink.write(kBeat, sizeof kBeat - 1)) return false;
              continue;
            }
            *sent = text;
            const std::string event = "event: state\ndata: " + text + "\n\n";
            if (!sink.write(event.data(), event.size())) return false;
            if (IsFinalState(state->value("state", ""))) {
              sink.done();
              return true;
            }
            return true;
          }
          return false;
        },
        [&c](bool) { --c.streams; });
  });
}

void AddCaptureChanges(httplib::Server& server, Context& c) {
  server.Post("/api/captures",
              WithBody([&c](const httplib::Request&, const std::string& body, httplib::Response& res) {
                CaptureRequest request;
                try {
                  request = ParseCaptureRequest(body);
                } catch (const InputError& e) {
                  return SendError(res, 400, e.what());
                }
                try {
                  const std::string id = c.jobs.Submit(request);
                  res.set_header("Location", "/api/captures/" + id);
                  SendJson(res, 202, {{"id", id}});
                } catch (const Busy& e) {
                  SendError(res, 409, e.what());
                } catch (const std::runtime_error& e) {
                  const bool no_space = std::string(e.what()).find("--keep-free") != std::string::npos;
                  SendError(res, no_space ? 507 : 503, e.what());
                }
              }));
  server.Post(R"(/api/captures/([^/]+)/cancel)",
              WithBody([&c](const httplib::Request& req, const std::string&, httplib::Response& res) {
                std::optional<nlohmann::json> r = CaptureOf(c, req, res);
                if (!r) return;
                if (!c.jobs.Cancel((*r)["id"]))
                  return SendError(res, 409,
                                   "capture " + (*r)["id"].get<std::string>() + " is not running (it is " +
                                       r->value("state", "") + ")");
                SendJson(res, 202, {{"id", (*r)["id"]}, {"cancel_requested", true}});
              }));
  server.Delete(R"(/api/captures/([^/]+))",
                WithBody([&c](const httplib::Request& req, const std::string&, httplib::Response& res) {
                  std::optional<nlohmann::json> r = CaptureOf(c, req, res);
                  if (!r) return;
                  if (!IsFinalState(r->value("state", "")))
                    return SendError(
                        res, 409,
                        "capture " + (*r)["id"].get<std::string>() + " is running: cancel it first");
                  std::lock_guard lock(c.exports);
                  c.store.Remove((*r)["id"]);
                  res.status = 204;
                }));
}

// An uploaded scene, unpacked in `folder`: where its files are (the folder,
// or the one folder it holds), checked as a bundle's scene would be.
fs::path CheckScene(const fs::path& folder) {
  fs::path root = folder;
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(folder)) entries.push_back(e.path());
  if (entries.size() == 1 && fs::is_directory(entries[0])) root = entries[0];
  if (!fs::is_regular_file(SceneFile(root)))
    throw InputError("the scene zip", "", "no scene.obj, scene.gltf, scene.glb or scene.ply");
  const Bundle scene = LoadSceneFolder(root, "the scene zip");
  if (!scene.tags) throw InputError("the scene zip", "", "no tags.json");
  if (!scene.camera) throw InputError("the scene zip", "", "no camera.json");
  return root;
}

}  // namespace

void AddCaptureRoutes(httplib::Server& server, Context& c) {
  AddCaptureReads(server, c);
  AddCaptureChanges(server, c);
}

void AddSceneRoutes(httplib::Server& server, Context& c) {
  server.Get("/api/scene", [&c](const httplib::Request&, httplib::Response& res) {
    const int version = c.store.LatestScene();
    if (version == 0) return SendError(res, 404, "no scene yet: PUT /api/scene with a zip");
    nlohmann::json about =
        ReadJsonFile((c.store.SceneDir(version) / "version.json").string(), "version.json");
    about["files"] = nlohmann::json::array();
    for (const auto& e : fs::recursive_directory_iterator(c.store.SceneDir(version)))
      if (e.is_regular_file() && e.path().filename() != kOutputMarker &&
          e.path().filename() != "version.json")
        about["files"].push_back(fs::relative(e.path(), c.store.SceneDir(version)).generic_string());
    SendJson(res, 200, about);
  });
  server.Put("/api/scene", [&c](const httplib::Request&, httplib::Response& res,
                                const httplib::ContentReader& read) {
    std::unique_lock lock(c.scenes, std::try_to_lock);
    if (!lock) return SendError(res, 409, "another scene upload is running");
    const fs::path staging = c.store.data() / "scenes" / (".deleted-upload-" + std::to_string(::getpid()));
    fs::remove_all(staging);
    fs::create_directories(staging / "unpacked");
    const RemovedOnExit cleanup{staging};
    const fs::path zip = staging / "scene.zip";
    {
      std::ofstream out(zip, std::ios::binary);
      uint64_t received = 0;
      const bool whole = read([&](const char* data, size_t length) {
        received += length;
        if (received > kMaxSceneUpload) return false;
        out.write(data, std::streamsize(length));
        return bool(out);
      });
      if (received > kMaxSceneUpload) return SendError(res, 413, "the scene zip is over 256 MiB");
      if (!whole || !out) return SendError(res, 400, "the upload did not arrive whole");
    }
    try {
      ExtractZip(zip, staging / "unpacked", ZipLimits{kMaxSceneEntries, uint64_t(1) << 30});
      const fs::path root = CheckScene(staging / "unpacked");
      const int version = c.store.AddScene(root, /*move=*/true);
      c.preview.SetLayout(ReadTagLayout(c.store.SceneDir(version)));
      SendJson(res, 201, {{"version", version}});
    } catch (const InputError& e) {
      SendError(res, 400, e.what());
    }
  });
}

}  // namespace lumiere::service
