#include "cli/signals.h"

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <thread>

#include "core/base/interrupt.h"

namespace lumiere {
namespace {

volatile std::sig_atomic_t g_signal = 0;

void OnSignal(int signal) {
  if (!g_signal) g_signal = signal;
}

// Polls for the signal (a handler may not start threads), then gives the
// cooperative stop kWatchdogSeconds before ending the process.
void Watchdog() {
  while (!g_signal) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::this_thread::sleep_for(std::chrono::duration<double>(kWatchdogSeconds));
  static const char kLine[] =
      "\ninterrupted: stopped where no progress is reported; nothing was committed (what was staged is "
      "removed by the next run)\n";
  [[maybe_unused]] const ssize_t written = ::write(STDERR_FILENO, kLine, sizeof(kLine) - 1);
  ::_exit(128 + g_signal);
}

}  // namespace

void InstallSignalHandlers(bool watchdog) {
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  SetInterruptCheck([] { return g_signal != 0; });
  if (watchdog) std::thread(Watchdog).detach();
}

int SignalReceived() { return int(g_signal); }

}  // namespace lumiere
