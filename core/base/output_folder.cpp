#include "core/base/output_folder.h"

#include <fstream>
#include <system_error>

#include "core/base/error.h"

namespace lumiere {
namespace fs = std::filesystem;

namespace {

// `p` without a trailing slash ("out/" -> "out"; "/" stays).
fs::path Normalised(const fs::path& p) {
  fs::path out = p.lexically_normal();
  if (!out.has_filename() && out.has_parent_path() && out != out.root_path()) out = out.parent_path();
  return out;
}

// The absolute path with symbolic links resolved as far as it exists.
fs::path Resolved(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? Normalised(fs::absolute(p)) : Normalised(r);
}

// Whether `inner` is `outer` or lies inside it (both resolved).
bool Within(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i)
    if (i == inner.end() || *i != *o) return false;
  return true;
}

// The first line of `folder`'s marker ("" without one).
std::string MarkerOf(const fs::path& folder) {
  std::ifstream marker(folder / kOutputMarker);
  std::string line;
  std::getline(marker, line);
  return line;
}

// Whether a folder between `target` and the input folder `source` (both
// resolved, `target` inside `source`) is an earlier lumiere output: then
// `target` is an output's file, not the input's.
bool InEarlierOutput(const fs::path& target, const fs::path& source) {
  for (fs::path p = target.parent_path(); p != source && Within(p, source); p = p.parent_path())
    if (MarkerOf(p) == MarkerLine("output")) return true;
  return false;
}

}  // namespace

fs::path CheckOutputFolder(const std::string& flag, const fs::path& out, const std::vector<fs::path>& inputs,
                           bool force, const std::string& kind) {
  const fs::path normalised = Normalised(out);
  if (normalised.empty()) throw InputError(flag, "", "an output folder is needed");
  const fs::path target = Resolved(normalised);
  // Inside an input (BUNDLE/out), only an empty folder or an earlier output of
  // this kind is replaced, even with --force: BUNDLE/frames is the input too.
  bool inside_input = false;
  for (const fs::path& input : inputs) {
    if (input.empty()) continue;
    const fs::path source = Resolved(input);
    if (Within(source, target))
      throw InputError(flag, "",
                       "'" + normalised.string() + "' is " +
                           (source == target ? "the input '" : "a folder that holds the input '") +
                           input.string() + "'; lumiere never replaces its input: choose another folder");
    if (Within(target, source)) inside_input = true;
  }
  std::error_code ec;
  const fs::file_status status = fs::status(normalised, ec);
  if (!fs::exists(status)) return normalised;
  if (!fs::is_directory(status))
    throw InputError(flag, "", "'" + normalised.string() + "' exists and is not a folder");
  const bool empty = fs::is_empty(normalised, ec);
  const bool ours = MarkerOf(normalised) == MarkerLine(kind);
  if (!empty && !ours && (!force || inside_input))
    throw InputError(
        flag, "",
        "'" + normalised.string() + "' exists and is not an earlier lumiere " + kind +
            " (it would be replaced whole): choose another folder, remove it" +
            (inside_input ? " (it is inside an input: --force does not apply)" : ", or pass --force"));
  return normalised;
}

std::string MarkerLine(const std::string& kind) { return "written by lumiere: " + kind; }

fs::path CheckOutputFile(const std::string& flag, const fs::path& out, const std::vector<fs::path>& inputs) {
  const fs::path normalised = Normalised(out);
  if (normalised.empty() || !normalised.has_filename())
    throw InputError(flag, "", "an output file name is needed");
  const fs::path target = Resolved(normalised);
  std::error_code ec;
  const bool exists = fs::exists(normalised, ec);
  for (const fs::path& input : inputs) {
    if (input.empty()) continue;
    const fs::path source = Resolved(input);
    // The input itself, or a file that exists inside an input folder (a
    // bundle's scene.obj, its camera.json beside an output camera.exr),
    // unless it is inside an earlier output there (BUNDLE/out/render.exr).
    if (source == target || (exists && Within(target, source) && !InEarlierOutput(target, source)))
      throw InputError(flag, "",
                       "'" + normalised.string() + "' is " +
                           (source == target ? "the input '" + input.string() + "'"
                                             : "a file of the input '" + input.string() + "'") +
                           "; lumiere never overwrites its input: choose another name");
  }
  if (fs::is_directory(normalised, ec))
    throw InputError(flag, "", "'" + normalised.string() + "' is a folder; a file name is expected");
  return normalised;
}

std::string SafeFileName(const std::string& name, std::set<std::string>* taken) {
  std::string out;
  for (char c : name) {
    const bool kept = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '-' || c == '_' || c == '.';
    out += kept ? c : '_';
  }
  while (!out.empty() && out.front() == '.') out.erase(out.begin());
  if (out.size() > 96) out.resize(96);
  if (out.empty()) out = "unnamed";
  std::string unique = out;
  for (int k = 2; taken->count(unique); ++k) unique = out + "-" + std::to_string(k);
  taken->insert(unique);
  return unique;
}

void MakeParentFolder(const std::string& flag, const std::filesystem::path& out) {
  if (out.parent_path().empty()) return;
  std::error_code error;
  std::filesystem::create_directories(out.parent_path(), error);
  if (error)
    throw InputError(flag, "",
                     "cannot make the folder " + out.parent_path().string() + ": " + error.message());
}

}  // namespace lumiere
