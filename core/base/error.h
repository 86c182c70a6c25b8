// Errors in two tiers (docs/architecture.md):
//  - InputError: the user's input is wrong. It names the file, the line or the
//    JSON field, and what was expected. `lumiere` exits with code 2.
//  - Cancelled: a long computation stopped because its progress callback
//    said so (Ctrl-C, SIGTERM, a cancelled job); nothing was written.
//    `lumiere` exits with code 130.
//  - anything else derived from std::exception is a runtime failure (exit 1).
// Expected, recoverable oddities (a degenerate polygon) are Warnings instead.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace lumiere {

class InputError : public std::runtime_error {
 public:
  // `where` is "" (the whole file), "line 12", "line 3, column 7" or
  // "field 'tags[0].size'".
  InputError(std::string file, std::string where, std::string what);

  const std::string& file() const { return file_; }
  const std::string& where() const { return where_; }
  const std::string& detail() const { return detail_; }

 private:
  std::string file_;
  std::string where_;
  std::string detail_;
};

// A size guard (docs/reliability.md): the input needs more than a limit allows,
// found before the allocation. Bad input (exit 2); `remedy` names the option
// that raises the limit or what else helps.
class LimitError : public InputError {
 public:
  LimitError(const std::string& what, const std::string& remedy)
      : InputError("", "", "size limit: " + what + "; " + remedy) {}
};

// what(): what the interruption leaves, as the user is told it
// ("interrupted: WHAT"): by default that nothing was written.
class Cancelled : public std::runtime_error {
 public:
  explicit Cancelled(const std::string& left = "no output written") : std::runtime_error(left) {}
};

// A non-fatal finding about the input, shown to the user and kept in reports.
struct Warning {
  std::string file;
  std::string where;  // as in InputError
  std::string message;

  std::string ToString() const;
};

using Warnings = std::vector<Warning>;

// "line N" / "line N, column M" / "field 'a.b'": the conventional `where`s.
std::string AtLine(int line);
std::string AtLineColumn(int line, int column);
std::string AtField(const std::string& path);

// Runs `check` (an options struct's Check()) and turns the
// std::invalid_argument it throws into an InputError of `source` (a flag, or
// "options"): a value out of range is bad usage (exit 2), before any work.
void CheckOptions(const std::string& source, const std::function<void()>& check);

}  // namespace lumiere
