// lumiere's exit codes (docs/cli.md), shared by every command line: runs a
// command and maps what it throws to its code, with one line on stderr:
//   0 success, 1 runtime failure, 2 bad input or usage (InputError, a
//   CaptureError of the request), 130 interrupted (Cancelled, or any failure
//   once Ctrl-C or SIGTERM arrived: nothing half-written).
#pragma once

#include <functional>

namespace lumiere {

int RunWithExitCodes(const std::function<int()>& run, const std::function<bool()>& interrupted);

}  // namespace lumiere
