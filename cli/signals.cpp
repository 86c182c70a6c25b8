#include "cli/signals.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstring>
#include <string>
#include <thread>

#include "core/base/interrupt.h"
#include "core/base/text_file.h"

namespace lumiere {
namespace {

volatile std::sig_atomic_t g_signal = 0;
// What the watchdog's line says was left, where a command knows better
// than "nothing was committed" (SetWatchdogNote).
std::string g_note_line;
std::atomic<const char*> g_note{nullptr};

void OnSignal(int signal) {
  if (!g_signal) g_signal = signal;
}

// Polls for the signal (a handler may not start threads), then gives the
// cooperative stop kWatchdogSeconds before ending the process.
void Watchdog() {
  while (!g_signal) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::this_thread::sleep_for(std::chrono::duration<double>(kWatchdogSeconds));
  static const char kLine[] =
      "\ninterrupted: stopped where no progress is reported; nothing was committed, what was staged is "
      "removed\n";
  RemoveStagedOutputs();  // as the cooperative stop would have (no commit follows a signal)
  const char* note = g_note.load();
  const char* line = note ? note : kLine;
  [[maybe_unused]] const ssize_t written = ::write(STDERR_FILENO, line, std::strlen(line));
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

void SetWatchdogNote(const std::string& left) {
  g_note_line = "\ninterrupted: stopped where no progress is reported; " + left + "\n";
  g_note.store(g_note_line.c_str());
}

}  // namespace lumiere
