#include "pipeline/stopwatch.h"

#include <unistd.h>

#include <fstream>
#include <sstream>

namespace lumiere {

std::chrono::steady_clock::time_point ProcessStart() {
  const auto now = std::chrono::steady_clock::now();
  std::ifstream stat("/proc/self/stat"), uptime("/proc/uptime");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const size_t paren = text.rfind(')');  // the command name may hold spaces
  double up = 0;
  if (paren == std::string::npos || !(uptime >> up)) return now;
  std::istringstream fields(text.substr(paren + 2));
  std::string field;
  for (int i = 3; i <= 22 && fields >> field; ++i)  // field 22: starttime
    if (i == 22) {
      const double age = up - std::stod(field) / double(sysconf(_SC_CLK_TCK));
      if (age >= 0 && age < 3600)
        return now - std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>(age));
    }
  return now;
}

}  // namespace lumiere
