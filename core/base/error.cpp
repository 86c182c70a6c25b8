#include "core/base/error.h"

namespace lumiere {
namespace {

// `text` fit for a terminal line: control characters (a NUL cut messages
// short) as \xHH, tabs and newlines kept; over `max` bytes, its start and
// its length (a 10 MB token was echoed whole).
std::string Printable(const std::string& text, size_t max) {
  std::string out;
  size_t i = 0;
  for (; i < text.size() && out.size() < max; ++i) {
    const unsigned char c = text[i];
    if ((c < 0x20 && c != '\n' && c != '\t') || c == 0x7f) {
      static const char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += char(c);
    }
  }
  if (i < text.size()) out += "... (" + std::to_string(text.size()) + " bytes in all)";
  return out;
}

std::string Compose(const std::string& file, const std::string& where, const std::string& what) {
  constexpr size_t kMaxPart = 2000;
  std::string s = Printable(file, kMaxPart);
  if (!where.empty()) {
    if (!s.empty()) s.append(": ");
    s.append(Printable(where, kMaxPart));
  }
  if (!s.empty()) s.append(": ");
  s.append(Printable(what, kMaxPart));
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
