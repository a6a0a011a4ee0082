// Outputs are written to a temporary name in the same directory and renamed into place,
// so a failure never leaves a half-written file.
#pragma once
#include <functional>
#include <string>

namespace sfcarve {

// Calls write(tmp_path) and renames tmp_path to `path` when it returns normally.
// On an exception the temporary is removed and the exception propagates.
// Throws Error(kIo) when the directory is not writable or the rename fails.
void writeAtomically(const std::string& path, const std::function<void(const std::string&)>& write);

// Throws Error(kIo) with a one-line message unless a file can be created in path's directory.
void checkWritable(const std::string& path);

}  // namespace sfcarve
