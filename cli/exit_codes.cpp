#include "cli/exit_codes.h"

#include <exception>
#include <iostream>

#include "capture/frame_source.h"
#include "core/base/error.h"

namespace lumiere {

namespace {

int Interrupted(int signal, const char* left = "no output written") {
  std::cerr << "\ninterrupted: " << left << "\n";
  return signal > 0 ? 128 + signal : 130;
}

}  // namespace

int RunWithExitCodes(const std::function<int()>& run, const std::function<int()>& signal_received) {
  try {
    return run();
  } catch (const Cancelled& e) {
    return Interrupted(signal_received(), e.what());
  } catch (const CaptureError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return e.kind() == CaptureFailure::kRequest ? 2 : 1;
  } catch (const InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    if (const int signal = signal_received()) return Interrupted(signal);
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  } catch (...) {
    std::cerr << "error: unknown failure\n";
    return 1;
  }
}

}  // namespace lumiere
