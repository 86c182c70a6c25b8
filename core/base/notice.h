// Process-wide notices for what happens beside a command's own work (a dead
// run's staging folder removed): the front end sets where they go once (the
// command line: a "note:" line on stderr, unless --quiet); unset, they are
// dropped. Each is one line.
#pragma once

#include <string>

namespace lumiere {

void SetNoticeSink(void (*sink)(const std::string& line));
void Notice(const std::string& line);

}  // namespace lumiere
