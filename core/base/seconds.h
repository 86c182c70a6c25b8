// Wall-clock seconds on the steady clock, for stage timings and time budgets.
#pragma once

#include <chrono>

namespace lumiere {

using SteadyClock = std::chrono::steady_clock;

// Seconds from `start` to now.
inline double SecondsSince(SteadyClock::time_point start) {
  return std::chrono::duration<double>(SteadyClock::now() - start).count();
}

}  // namespace lumiere
