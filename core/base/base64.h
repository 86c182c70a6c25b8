// Base64 (RFC 4648) for embedding files in HTML and glTF data URIs.
#pragma once

#include <string>

namespace lumiere {

std::string Base64(const std::string& bytes);

}  // namespace lumiere
