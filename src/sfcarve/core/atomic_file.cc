#include "sfcarve/core/atomic_file.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>

#include "sfcarve/core/cancel.h"
#include "sfcarve/core/error.h"

namespace sfcarve {
namespace fs = std::filesystem;

namespace {

// Temporaries in flight; the mutex also guards every rename into place.
std::mutex& registryMutex() {
  static std::mutex* m = new std::mutex;  // never destroyed: usable until _exit
  return *m;
}
std::set<std::string>& registry() {
  static auto* s = new std::set<std::string>;
  return *s;
}

// Registers a temporary for its lifetime.
struct TempGuard {
  explicit TempGuard(std::string p) : path(std::move(p)) {
    std::lock_guard<std::mutex> lock(registryMutex());
    registry().insert(path);
  }
  ~TempGuard() {
    std::lock_guard<std::mutex> lock(registryMutex());
    registry().erase(path);
  }
  std::string path;
};

}  // namespace

TemporaryFileGuard::TemporaryFileGuard(std::vector<std::string> paths) : paths_(std::move(paths)) {
  std::lock_guard<std::mutex> lock(registryMutex());
  for (const auto& p : paths_) registry().insert(p);
}

TemporaryFileGuard::~TemporaryFileGuard() {
  std::lock_guard<std::mutex> lock(registryMutex());
  for (const auto& p : paths_) registry().erase(p);
}

void removeTemporaryFilesAndLock() {
  registryMutex().lock();  // deliberately never unlocked
  for (const auto& p : registry()) ::unlink(p.c_str());
  registry().clear();
}

static std::string tempNameFor(const std::string& path) {
  fs::path p(path);
  return (p.parent_path() / ("." + p.filename().string() + ".tmp" + std::to_string(::getpid())))
      .string();
}

void checkWritable(const std::string& path) {
  const std::string tmp = tempNameFor(path);
  TempGuard guard(tmp);
  std::ofstream f(tmp, std::ios::binary);
  if (!f) throwError(ErrorCode::kIo, "cannot write output '" + path + "': directory not writable or missing");
  f.close();
  std::remove(tmp.c_str());
}

void writeAtomically(const std::string& path,
                     const std::function<void(const std::string&)>& write) {
  checkWritable(path);
  const std::string tmp = tempNameFor(path);
  TempGuard guard(tmp);
  std::error_code ec;
  try {
    write(tmp);
    std::lock_guard<std::mutex> lock(registryMutex());
    throwIfCancelled();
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
