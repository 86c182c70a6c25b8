// Paths named inside a bundle (frame files, response files, MTL libraries)
// must stay inside the bundle folder.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace lumiere {

// `root / relative` when `relative` is a relative path that, lexically and
// after resolving symbolic links, stays inside `root`; nullopt otherwise.
std::optional<std::filesystem::path> ResolveInside(const std::filesystem::path& root,
                                                   const std::string& relative);

}  // namespace lumiere
