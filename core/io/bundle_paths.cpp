#include "core/io/bundle_paths.h"

#include <system_error>

namespace lumiere {

std::optional<std::filesystem::path> ResolveInside(const std::filesystem::path& root,
                                                   const std::string& relative) {
  namespace fs = std::filesystem;
  if (relative.empty() || relative.find('\0') != std::string::npos) return std::nullopt;
  const fs::path rel(relative);
  if (rel.is_absolute() || rel.has_root_name() || rel.has_root_directory()) return std::nullopt;
  const fs::path normal = rel.lexically_normal();
  if (normal.empty() || *normal.begin() == "..") return std::nullopt;
  const fs::path joined = root / normal;
  // Symbolic links may still lead out: compare the resolved paths.
  std::error_code ec;
  const fs::path real_root = fs::weakly_canonical(root, ec);
  if (ec) return std::nullopt;
  const fs::path real = fs::weakly_canonical(joined, ec);
  if (ec) return std::nullopt;
  const fs::path inside = real.lexically_relative(real_root);
  if (inside.empty() || *inside.begin() == "..") return std::nullopt;
  return joined;
}

}  // namespace lumiere
