// What this lumiere was built from: its version and the library versions that
// CMake found at configure time.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace lumiere {

std::string Version();
// (library, version or "absent"), in a stable order.
std::vector<std::pair<std::string, std::string>> BuildLibraries();

}  // namespace lumiere
