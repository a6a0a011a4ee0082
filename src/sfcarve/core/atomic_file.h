// Outputs are written to a temporary name in the same directory and renamed into place,
// so a failure never leaves a half-written file.
//
// The temporaries in flight are registered in the run's context (run_context.h), so a front end
// that ends the process at once (a signal watchdog) can remove them first
// (RunContext::removeTemporaryFilesAndLock). Without a context argument a fresh one is used:
// nothing is cancelled and nobody else sees the registry.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "sfcarve/core/run_context.h"

namespace sfcarve {

// Calls write(tmp_path) and renames tmp_path to `path` when it returns normally.
// On an exception the temporary is removed and the exception propagates.
// While write() runs, tmp_path is registered in `run`. Just before the rename (under
// run.lockTemporaries()) run.throwIfCancelled() is checked, so a cancelled run never replaces a
// file. Throws Error(kIo) when the directory is not writable or the rename fails.
void writeAtomically(const std::string& path, const std::function<void(const std::string&)>& write,
                     const RunContext& run = RunContext());

// Throws Error(kIo) with a one-line message unless a file can be created in path's directory.
// The probe file is registered in `run` while it exists.
void checkWritable(const std::string& path, const RunContext& run = RunContext());

// Registers files that are not final yet (e.g. "X.partial" renamed later) in `run` for the
// guard's lifetime, so RunContext::removeTemporaryFilesAndLock() removes them too.
class TemporaryFileGuard {
 public:
  TemporaryFileGuard(const RunContext& run, std::vector<std::string> paths);
  ~TemporaryFileGuard();
  TemporaryFileGuard(const TemporaryFileGuard&) = delete;
  TemporaryFileGuard& operator=(const TemporaryFileGuard&) = delete;

 private:
  const RunContext& run_;
  std::vector<std::string> paths_;
};

}  // namespace sfcarve
