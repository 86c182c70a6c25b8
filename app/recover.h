// The recovery pipeline behind `lumiere recover`, callable from other
// commands too (`lumiere capture --then recover`).
#pragma once

#include <functional>
#include <string>

#include "core/forward.h"
#include "core/inverse.h"
#include "core/ladder.h"

namespace lumiere {

struct RecoverSettings {
  std::string bundle, out;
  bool quiet = false, json = false;
  ForwardOptions forward;
  DiffuseRecoveryOptions recovery;
  LadderOptions ladder;
  double element_size = 0;    // metres; 0: the model's largest extent / 16
  std::string registration;   // reuse this registration.json (no detection)
  bool single_frame = false;  // read one frame even when the shots form a bracket
  double budget = 0;          // seconds for the whole command (core/budget.h); 0: the defaults, no deadline
};

// Registers, simulates, recovers and writes DIR whole (or nothing); returns
// the exit code. `interrupted` says whether Ctrl-C or SIGTERM arrived.
int RunRecover(RecoverSettings settings, const std::function<bool()>& interrupted);

}  // namespace lumiere
