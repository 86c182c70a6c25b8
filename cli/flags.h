// Checks every command line's numeric flags share.
#pragma once

#include <CLI/CLI.hpp>

namespace lumiere {

// Every floating-point option of `app` and its subcommands (CLI11's "FLOAT"
// type) refuses NaN and infinities, which pass any range check (NaN
// compares false with every bound): a usage error, exit 2, naming the
// option. Call it once all options are added.
void RefuseNonFiniteNumbers(CLI::App* app);

// --max-memory GIB: the most the radiosity's form factors (and hierarchical
// radiosity's links) may take before the command refuses (docs/reliability.md).
void AddMaxMemoryFlag(CLI::App* command, double* gib);

}  // namespace lumiere
