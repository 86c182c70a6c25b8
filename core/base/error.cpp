#include "core/base/error.h"

namespace lumiere {
namespace {

std::string Compose(const std::string& file, const std::string& where, const std::string& what) {
  std::string s = file;
  if (!where.empty()) {
    if (!s.empty()) s.append(": ");
    s.append(where);
  }
  if (!s.empty()) s.append(": ");
  s.append(what);
  return s;
}

}  // namespace

InputError::InputError(std::string file, std::string where, std::string what)
    : std::runtime_error(Compose(file, where, what)),
      file_(std::move(file)),
      where_(std::move(where)),
      detail_(std::move(what)) {}

std::string Warning::ToString() const { return Compose(file, where, message); }

std::string AtLine(int line) { return "line " + std::to_string(line); }

std::string AtLineColumn(int line, int column) {
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

std::string AtField(const std::string& path) { return "field '" + path + "'"; }

void CheckOptions(const std::string& source, const std::function<void()>& check) {
  try {
    check();
  } catch (const std::invalid_argument& e) {
    throw InputError(source, "", e.what());
  }
}

}  // namespace lumiere
