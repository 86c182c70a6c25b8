// `lumiere recover` as other commands call it too (`lumiere capture --then
// recover`): the pipeline (pipeline/recover.h) with a progress line on the
// terminal and the summary (or materials.json with --json) on stdout.
#pragma once

#include <functional>
#include <string>

#include "pipeline/recover.h"

namespace lumiere {

struct RecoverSettings {
  RecoverRequest request;
  bool quiet = false;  // no progress, notes or summary
  bool json = false;   // materials.json on stdout instead of the summary
};

// Registers, simulates, recovers and writes the output folder whole (or
// nothing). `interrupted` says whether Ctrl-C or SIGTERM arrived (the run
// then throws Cancelled, saying `left_if_cancelled` when given: what an
// earlier step of the command did write).
RecoverResult RunRecover(const RecoverSettings& settings, const std::function<bool()>& interrupted,
                         const std::string& left_if_cancelled = "");

}  // namespace lumiere
