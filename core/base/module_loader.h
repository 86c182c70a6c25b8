// Loading lumiere's own plug-in modules with dlopen: the image codecs
// (core/io/image_codecs.h) and the libcamera frame source
// (capture/libcamera_module.h). Each module exports one C function that
// returns its table of functions, whose first member is the int version of
// the table's layout; a module of another build is refused.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace lumiere {

// Where a module is looked for: the path that `variable` names when it is
// set (that one only), else beside the executable, then in ../lib/lumiere/ from it (the install tree), then
// `build_path` (its place in the build tree, for the tests; null for none).
std::vector<std::filesystem::path> ModuleCandidates(const char* file, const char* variable,
                                                    const char* build_path);

// The table of the first candidate that loads, has `entry` and whose table
// is of `abi_version`; null when none does, with *tried listing each path
// and why ("\n  PATH: REASON" each). A module loaded is never closed.
const void* LoadModuleTable(const std::vector<std::filesystem::path>& candidates, const char* entry,
                            int abi_version, std::string* tried);

}  // namespace lumiere
