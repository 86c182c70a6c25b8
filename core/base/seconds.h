// Wall-clock seconds on the steady clock, for stage timings and time
// budgets; and the UTC date and time as text, for records and tables.
#pragma once

#include <chrono>
#include <ctime>
#include <string>

namespace lumiere {

using SteadyClock = std::chrono::steady_clock;

// Seconds from `start` to now.
inline double SecondsSince(SteadyClock::time_point start) {
  return std::chrono::duration<double>(SteadyClock::now() - start).count();
}

// Now, in UTC, as strftime's `format` writes it (ISO 8601 by default).
inline std::string UtcNow(const char* format = "%Y-%m-%dT%H:%M:%SZ") {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[64];
  return std::strftime(text, sizeof text, format, &tm) ? text : "";
}

}  // namespace lumiere
