#include "core/base/interrupt.h"

#include <atomic>

#include "core/base/error.h"

namespace lumiere {
namespace {

std::atomic<bool (*)()> g_check{nullptr};

}  // namespace

void SetInterruptCheck(bool (*interrupted)()) { g_check = interrupted; }

bool Interrupted() {
  bool (*check)() = g_check;
  return check && check();
}

void ThrowIfInterrupted() {
  if (Interrupted()) throw Cancelled();
}

}  // namespace lumiere
