// Outputs are written to a temporary name in the same directory and renamed into place,
// so a failure never leaves a half-written file.
#pragma once
#include <functional>
#include <string>
#include <vector>

namespace sfcarve {

// Calls write(tmp_path) and renames tmp_path to `path` when it returns normally.
// On an exception the temporary is removed and the exception propagates.
// While write() runs, tmp_path is registered (removeTemporaryFiles()). Just before the rename
// throwIfCancelled() (cancel.h) is checked, so a cancelled run never replaces a file.
// Throws Error(kIo) when the directory is not writable or the rename fails.
void writeAtomically(const std::string& path, const std::function<void(const std::string&)>& write);

// Throws Error(kIo) with a one-line message unless a file can be created in path's directory.
void checkWritable(const std::string& path);

// Registers files that are not final yet (e.g. "X.partial" renamed later) for the guard's
// lifetime, so removeTemporaryFilesAndLock() removes them too.
class TemporaryFileGuard {
 public:
  explicit TemporaryFileGuard(std::vector<std::string> paths);
  ~TemporaryFileGuard();
  TemporaryFileGuard(const TemporaryFileGuard&) = delete;
  TemporaryFileGuard& operator=(const TemporaryFileGuard&) = delete;

 private:
  std::vector<std::string> paths_;
};

// Removes every temporary file writeAtomically()/checkWritable() currently has open, and keeps
// the registry locked until the process ends, so no rename can follow: for a front end that
// terminates the process (e.g. a signal watchdog) right after. Never returns the lock.
void removeTemporaryFilesAndLock();

}  // namespace sfcarve
