// Cooperative cancellation of a running pipeline (SIGINT / SIGTERM in the CLI).
//
// One process-wide flag: a front end's signal handler calls requestCancel(signal); the long
// loops of the library poll throwIfCancelled(), which throws Error(ErrorCode::kCancelled).
// exitCode(kCancelled) is 128 + the signal number (130 SIGINT, 143 SIGTERM), as shells report.
#pragma once

namespace sfcarve {

// Sets the flag; `signal_number` (e.g. SIGINT) is kept for the exit code. Async-signal-safe.
// The first request wins; later ones do not change the signal number.
void requestCancel(int signal_number);

// True once requestCancel() was called (and not reset).
bool cancelRequested();

// The signal number passed to the first requestCancel(), 0 when none.
int cancelSignal();

// Throws Error(kCancelled, "interrupted by SIGINT") when cancelRequested(). Cheap (one relaxed
// atomic load): call it once per outer-loop iteration of any stage that can run for seconds.
void throwIfCancelled();

// Clears the flag (tests, or a front end that handled the cancel and goes on).
void resetCancel();

}  // namespace sfcarve
