// lumiere's version (CMakeLists.txt's project VERSION), for what lumiere
// writes: materials.json's `lumiere.version`, the EXR outputs' metadata.
#pragma once

namespace lumiere {

inline constexpr const char* kLumiereVersion = LUMIERE_VERSION;

}  // namespace lumiere
