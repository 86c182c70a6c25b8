// The process's interrupt, for what no progress callback reaches: a command
// line sets the check once (cli/signals.h: SIGINT or SIGTERM arrived), and
// every commit of an output (StagedDir::Commit, WriteFileAtomic's rename)
// asks it first, so that an interrupted command never reports success with
// an output it finished after the signal. Unset, nothing is ever interrupted.
#pragma once

namespace lumiere {

void SetInterruptCheck(bool (*interrupted)());
bool Interrupted();
// Throws Cancelled once interrupted.
void ThrowIfInterrupted();

}  // namespace lumiere
