#include "core/base/module_loader.h"

#include <dlfcn.h>

#include <cstdlib>
#include <system_error>

namespace lumiere {
namespace {

// The table at `path`, or null with *why.
const void* TryLoad(const std::filesystem::path& path, const char* entry_name, int abi_version,
                    std::string* why) {
  void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* error = ::dlerror();
    *why = error ? error : "dlopen failed";
    return nullptr;
  }
  using Entry = const void* (*)();
  const auto entry = reinterpret_cast<Entry>(::dlsym(handle, entry_name));
  const void* table = entry ? entry() : nullptr;
  // Every table begins with its int abi_version.
  const int version = table ? *static_cast<const int*>(table) : 0;
  if (!table || version != abi_version) {
    *why = !entry ? std::string("it has no ") + entry_name
                  : "its interface is version " + std::to_string(version) + ", lumiere's " +
                        std::to_string(abi_version) + " (a module from another build)";
    ::dlclose(handle);
    return nullptr;
  }
  return table;  // never closed: the process keeps the module's libraries to its end
}

}  // namespace

std::vector<std::filesystem::path> ModuleCandidates(const char* file, const char* variable,
                                                    const char* build_path) {
  if (const char* named = std::getenv(variable); named && *named) return {std::filesystem::absolute(named)};
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  const std::filesystem::path executable = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    out.push_back(executable.parent_path() / file);
    // Where `cmake --install` puts the modules: PREFIX/lib/lumiere beside PREFIX/bin.
    out.push_back(executable.parent_path().parent_path() / "lib" / "lumiere" / file);
  }
  if (build_path && (out.empty() || out.front() != build_path)) out.emplace_back(build_path);
  return out;
}

const void* LoadModuleTable(const std::vector<std::filesystem::path>& candidates, const char* entry,
                            int abi_version, std::string* tried) {
  for (const auto& path : candidates) {
    std::string why;
    if (const void* table = TryLoad(path, entry, abi_version, &why)) return table;
    *tried += "\n  " + path.string() + ": " + why;
  }
  return nullptr;
}

}  // namespace lumiere
