#include "service/store.h"

#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <random>
#include <regex>
#include <set>

#include "capture/capture_session.h"
#include "core/base/json_field.h"
#include "core/base/output_folder.h"
#include "core/base/seconds.h"
#include "core/base/text_file.h"

namespace lumiere {
namespace {

namespace fs = std::filesystem;

// Whether scene folder `folder` holds what `version` does: the same scene
// files (kSceneFolderFiles), byte for byte, and the version nothing else.
bool SameScene(const fs::path& folder, const fs::path& version) {
  std::set<std::string> names(std::begin(kSceneFolderFiles), std::end(kSceneFolderFiles));
  for (const auto& e : fs::recursive_directory_iterator(version)) {
    const std::string name = fs::relative(e.path(), version).string();
    if (e.is_regular_file() && name != "version.json" && name != kOutputMarker && !names.count(name))
      return false;
  }
  for (const std::string& name : names) {
    const bool here = fs::is_regular_file(folder / name), there = fs::is_regular_file(version / name);
    if (here != there) return false;
    if (here && ReadTextFile(folder / name, name) != ReadTextFile(version / name, name)) return false;
  }
  return true;
}

}  // namespace

bool IsFinalState(const std::string& state) {
  return state == kDone || state == kFailed || state == kCancelled || state == kInterrupted;
}

bool IsCaptureId(const std::string& id) {
  static const std::regex form("[0-9]{8}-[0-9]{6}-[0-9a-f]{4}");
  return id.size() == 20 && std::regex_match(id, form);
}

Store::Store(fs::path data, std::function<uint64_t()> free_bytes)
    : data_(std::move(data)), free_bytes_(std::move(free_bytes)) {
  fs::create_directories(data_ / "captures");
  fs::create_directories(data_ / "scenes");
  for (nlohmann::json record : Records()) {
    const std::string state = record.value("state", "");
    if (IsFinalState(state)) continue;
    // A recovery that its worker committed as the service died is not this
    // record's: removed, as the record says.
    std::error_code ignored;
    if (state == kRecovering) fs::remove_all(CaptureDir(record.value("id", "")) / "out", ignored);
    record["error"] =
        "the service stopped while this capture was " + state + "; nothing of that step was kept";
    record["interrupted_in"] = state;
    record["state"] = kInterrupted;
    WriteRecord(record);
  }
  // What a deletion or an upload left half-done when the service was killed.
  for (const fs::path& dir : {data_ / "captures", data_ / "scenes"})
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().filename().string().rfind(".deleted-", 0) == 0) fs::remove_all(e.path());
}

std::string Store::NewCaptureId() {
  static std::mt19937 random{std::random_device{}()};
  std::lock_guard lock(mutex_);
  for (;;) {
    char suffix[8];
    std::snprintf(suffix, sizeof suffix, "%04x", unsigned(random() & 0xffff));
    const std::string id = UtcNow("%Y%m%d-%H%M%S-") + suffix;
    if (!fs::exists(CaptureDir(id))) {
      fs::create_directories(CaptureDir(id));
      return id;
    }
  }
}

fs::path Store::CaptureDir(const std::string& id) const { return data_ / "captures" / id; }

std::optional<nlohmann::json> Store::Record(const std::string& id) const {
  if (!IsCaptureId(id)) return std::nullopt;
  const fs::path file = CaptureDir(id) / "job.json";
  std::error_code error;
  if (!fs::is_regular_file(file, error)) return std::nullopt;
  try {
    return ReadJsonFile(file.string(), "job.json");
  } catch (const std::exception&) {
    return std::nullopt;  // a record another version wrote badly: not listed
  }
}

void Store::WriteRecord(const nlohmann::json& record) {
  const std::string id = record.at("id").get<std::string>();
  if (!IsCaptureId(id)) throw std::logic_error("WriteRecord: not a capture id: " + id);
  if (!record.contains("created")) throw std::logic_error("WriteRecord: no 'created'");
  WriteFileAtomic(CaptureDir(id) / "job.json", ToJsonText(record, 1) + "\n");
}

std::vector<nlohmann::json> Store::Records() const {
  std::vector<nlohmann::json> out;
  for (const auto& e : fs::directory_iterator(data_ / "captures"))
    if (std::optional<nlohmann::json> r = Record(e.path().filename().string())) out.push_back(std::move(*r));
  std::sort(out.begin(), out.end(), [](const nlohmann::json& a, const nlohmann::json& b) {
    return a.value("id", "") > b.value("id", "");
  });
  return out;
}

bool Store::Remove(const std::string& id) {
  if (!IsCaptureId(id) || !fs::is_directory(CaptureDir(id))) return false;
  const fs::path away = data_ / "captures" / (".deleted-" + id);
  fs::rename(CaptureDir(id), away);
  fs::remove_all(away);
  return true;
}

int Store::LatestScene() const {
  int latest = 0;
  for (const auto& e : fs::directory_iterator(data_ / "scenes")) {
    const std::string name = e.path().filename().string();
    if (!name.empty() && name.size() < 9 && std::all_of(name.begin(), name.end(), ::isdigit) &&
        fs::is_regular_file(e.path() / "version.json"))
      latest = std::max(latest, std::stoi(name));
  }
  return latest;
}

fs::path Store::SceneDir(int version) const { return data_ / "scenes" / std::to_string(version); }

int Store::AddScene(const fs::path& folder, bool move, bool same_as_latest) {
  std::lock_guard lock(mutex_);
  const int latest = LatestScene();
  if (same_as_latest && latest > 0 && SameScene(folder, SceneDir(latest))) return latest;
  const int version = latest + 1;
  StagedDir staged(SceneDir(version), "scene");
  if (move) {
    for (const auto& e : fs::directory_iterator(folder))
      fs::rename(e.path(), staged.path() / e.path().filename());
  } else {
    // What a capture takes from a scene folder, and nothing else (a bundle
    // given as the scene keeps its frames to itself).
    for (const char* name : kSceneFolderFiles)
      if (fs::is_regular_file(folder / name)) fs::copy_file(folder / name, staged.path() / name);
  }
  const nlohmann::json about = {
      {"version", version}, {"created", UtcNow()}, {"from", move ? "upload" : fs::absolute(folder).string()}};
  WriteFileAtomic(staged.path() / "version.json", ToJsonText(about, 1) + "\n");
  staged.Commit();
  return version;
}

uint64_t Store::FreeBytes() const {
  if (free_bytes_) return free_bytes_();
  struct statvfs s {};
  if (statvfs(data_.c_str(), &s) != 0) return 0;
  return uint64_t(s.f_bavail) * s.f_frsize;
}

std::vector<std::string> Store::EnsureFree(uint64_t keep_free) {
  std::vector<std::string> removed;
  if (keep_free == 0) return removed;
  std::vector<nlohmann::json> records = Records();
  std::reverse(records.begin(), records.end());  // oldest first
  for (const nlohmann::json& r : records) {
    if (FreeBytes() >= keep_free) break;
    if (!IsFinalState(r.value("state", ""))) continue;
    if (Remove(r.value("id", ""))) removed.push_back(r.value("id", ""));
  }
  if (FreeBytes() < keep_free)
    throw std::runtime_error(data_.string() + ": " + std::to_string(FreeBytes() >> 20) +
                             " MiB free, below --keep-free (" + std::to_string(keep_free >> 20) +
                             " MiB), and no finished capture is left to remove");
  return removed;
}

}  // namespace lumiere
