// The page's files (service/web/), built into the executable so that the
// page works with no network and no install tree (service/embed.cmake
// writes web_assets.cpp from them).
#pragma once
#include <string_view>
#include <vector>

namespace lumiere {

struct WebAsset {
  const char* path;  // "/index.html", "/app.js", ...
  const char* type;  // its Content-Type
  std::string_view body;
};

const std::vector<WebAsset>& WebAssets();

}  // namespace lumiere
