// Runs a third-party reader once in a forked child process first, so an input that makes it
// crash (assimp's 3MF / zip assertions, OpenVDB on a corrupt .vdb) becomes an error, not a
// dead process.
#pragma once
#include <functional>
#include <string>

#include "sfcarve/core/run_context.h"

namespace sfcarve {

// Forks; the child calls `probe` and exits. When the probe throws, throws Error(kBadInput)
// "cannot read 'PATH': WHAT is corrupt: MESSAGE" with the child's exception message (the caller
// does not read the file itself then: a reader that throws may have written past its buffers
// first). When the child is killed by a signal (abort, segfault) or does not finish within
// `timeout_seconds`, throws Error(kBadInput) "cannot read 'PATH': WHAT is corrupt (...)".
// When fork() fails the probe is skipped. The child's stdout / stderr are discarded.
// A cancel of `run` while the child runs (a terminal's ^C reaches the child too) is reported as
// the cancel (run.throwIfCancelled()), not as a corrupt file.
void probeInChildProcess(const std::string& path, const std::string& what,
                         const std::function<void()>& probe, unsigned timeout_seconds = 120,
                         const RunContext& run = RunContext());

}  // namespace sfcarve
