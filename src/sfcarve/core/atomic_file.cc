#include "sfcarve/core/atomic_file.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>

#include "sfcarve/core/error.h"

namespace sfcarve {
namespace fs = std::filesystem;

TemporaryFileGuard::TemporaryFileGuard(const RunContext& run, std::vector<std::string> paths)
    : run_(run), paths_(std::move(paths)) {
  for (const auto& p : paths_) run_.addTemporary(p);
}

TemporaryFileGuard::~TemporaryFileGuard() {
  for (const auto& p : paths_) run_.removeTemporary(p);
}

static std::string tempNameFor(const std::string& path) {
  fs::path p(path);
  return (p.parent_path() / ("." + p.filename().string() + ".tmp" + std::to_string(::getpid())))
      .string();
}

void checkWritable(const std::string& path, const RunContext& run) {
  const std::string tmp = tempNameFor(path);
  const TemporaryFileGuard guard(run, {tmp});
  std::ofstream f(tmp, std::ios::binary);
  if (!f) throwError(ErrorCode::kIo, "cannot write output '" + path + "': directory not writable or missing");
  f.close();
  std::remove(tmp.c_str());
}

void writeAtomically(const std::string& path,
                     const std::function<void(const std::string&)>& write, const RunContext& run) {
  checkWritable(path, run);
  const std::string tmp = tempNameFor(path);
  const TemporaryFileGuard guard(run, {tmp});
  std::error_code ec;
  try {
    write(tmp);
    const std::unique_lock<std::mutex> lock = run.lockTemporaries();
    run.throwIfCancelled();
    fs::rename(tmp, path, ec);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  if (ec) {
    std::remove(tmp.c_str());
    throwError(ErrorCode::kIo, "cannot write output '" + path + "': " + ec.message());
  }
}

}  // namespace sfcarve
