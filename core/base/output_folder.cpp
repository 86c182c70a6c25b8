#include "core/base/output_folder.h"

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

}  // namespace

fs::path CheckOutputFolder(const std::string& flag, const fs::path& out, const std::vector<fs::path>& inputs,
                           bool force) {
  const fs::path normalised = Normalised(out);
  if (normalised.empty()) throw InputError(flag, "", "an output folder is needed");
  const fs::path target = Resolved(normalised);
  for (const fs::path& input : inputs) {
    if (input.empty()) continue;
    const fs::path source = Resolved(input);
    if (Within(source, target))
      throw InputError(flag, "",
                       "'" + normalised.string() + "' is " +
                           (source == target ? "the input '" : "a folder that holds the input '") +
                           input.string() + "'; lumiere never replaces its input: choose another folder");
  }
  std::error_code ec;
  const fs::file_status status = fs::status(normalised, ec);
  if (!fs::exists(status)) return normalised;
  if (!fs::is_directory(status))
    throw InputError(flag, "", "'" + normalised.string() + "' exists and is not a folder");
  const bool empty = fs::is_empty(normalised, ec);
  const bool ours = fs::exists(normalised / kOutputMarker, ec);
  if (!empty && !ours && !force)
    throw InputError(flag, "",
                     "'" + normalised.string() +
                         "' exists and is not an earlier lumiere output (it would be replaced whole): "
                         "choose another folder, remove it, or pass --force");
  return normalised;
}

fs::path CheckOutputFile(const std::string& flag, const fs::path& out, const std::vector<fs::path>& inputs) {
  const fs::path normalised = Normalised(out);
  if (normalised.empty() || !normalised.has_filename())
    throw InputError(flag, "", "an output file name is needed");
  const fs::path target = Resolved(normalised);
  for (const fs::path& input : inputs)
    if (!input.empty() && Resolved(input) == target)
      throw InputError(flag, "",
                       "'" + normalised.string() + "' is the input '" + input.string() +
                           "'; lumiere never overwrites its input: choose another name");
  std::error_code ec;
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

}  // namespace lumiere
