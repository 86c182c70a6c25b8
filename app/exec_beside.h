// Commands whose program is an executable of its own beside lumiere
// (`lumiere bench` runs lumiere-bench, `lumiere serve` lumiere-serve), so
// that the command line maps none of their libraries.
#pragma once
#include <string>
#include <vector>

namespace lumiere {

// Replaces this process with `program` (a file beside this executable) and
// `args`; returns only by throwing std::runtime_error, naming `command`.
[[noreturn]] void ExecBeside(const std::string& program, const std::vector<std::string>& args,
                             const std::string& command);

}  // namespace lumiere
