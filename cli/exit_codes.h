// lumiere's exit codes (docs/cli.md), shared by every command line: runs a
// command and maps what it throws to its code, with one line on stderr:
//   0 success, 1 runtime failure, 2 bad input or usage (InputError, a
//   CaptureError of the request), 128 + the signal when interrupted (130 for
//   Ctrl-C, 143 for SIGTERM; 130 for a Cancelled with no signal): a Cancelled,
//   or any failure once the signal arrived; nothing half-written.
#pragma once

#include <functional>

namespace lumiere {

// `signal_received`: the signal that asked the run to stop (SIGINT, SIGTERM),
// 0 while none has.
int RunWithExitCodes(const std::function<int()>& run, const std::function<int()>& signal_received);

}  // namespace lumiere
