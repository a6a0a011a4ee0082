// SIGINT / SIGTERM handling of the CLI.
#pragma once
#include "sfcarve/core/run_context.h"

namespace sfcarve::cli {

// Installs handlers for SIGINT and SIGTERM and starts a watchdog thread. A signal cancels `run`
// (RunContext::requestCancel, run_context.h): the running stage throws CancelledError at its
// next poll, the error boundary removes partial outputs and the process exits 128 + N (130,
// 143). Should a stage not poll in time, the watchdog removes every temporary output file
// registered in `run` (RunContext::removeTemporaryFilesAndLock) and ends the process with the
// same code 0.7 s after the signal (at once on a second signal), so a run always stops within a
// second and never leaves a partial file. The handler reaches `run` through one pointer of the
// CLI's (a signal handler takes no argument): `run` must live until the process ends. Call
// once, before any work.
void installSignalHandlers(RunContext* run);

}  // namespace sfcarve::cli
