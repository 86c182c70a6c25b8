#include "cli/exit_codes.h"

#include <exception>
#include <iostream>

#include "capture/frame_source.h"
#include "core/base/error.h"

namespace lumiere {

int RunWithExitCodes(const std::function<int()>& run, const std::function<bool()>& interrupted) {
  try {
    return run();
  } catch (const Cancelled&) {
    std::cerr << "\ninterrupted: no output written\n";
    return 130;
  } catch (const CaptureError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return e.kind() == CaptureFailure::kRequest ? 2 : 1;
  } catch (const InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    if (interrupted()) {
      std::cerr << "\ninterrupted: no output written\n";
      return 130;
    }
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  } catch (...) {
    std::cerr << "error: unknown failure\n";
    return 1;
  }
}

}  // namespace lumiere
