// SIGINT / SIGTERM handling of the CLI.
#pragma once

namespace sfcarve::cli {

// Installs handlers for SIGINT and SIGTERM and starts a watchdog thread. A signal sets the
// library's cancel flag (cancel.h): the running stage throws Error(kCancelled) at its next
// poll, the error boundary removes partial outputs and the process exits 128 + N (130, 143).
// Should a stage not poll in time, the watchdog removes every temporary output file
// (atomic_file.h) and ends the process with the same code 0.7 s after the signal (at once on
// a second signal), so a run always stops within a second and never leaves a partial file.
// Call once, before any work.
void installSignalHandlers();

}  // namespace sfcarve::cli
