#include "sfcarve/atomic_file.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "sfcarve/error.h"

namespace sfcarve {
namespace fs = std::filesystem;

static std::string tempNameFor(const std::string& path) {
  fs::path p(path);
  return (p.parent_path() / ("." + p.filename().string() + ".tmp" + std::to_string(::getpid())))
      .string();
}

void checkWritable(const std::string& path) {
  const std::string tmp = tempNameFor(path);
  std::ofstream f(tmp, std::ios::binary);
  if (!f) throwError(ErrorCode::kIo, "cannot write output '" + path + "': directory not writable or missing");
  f.close();
  std::remove(tmp.c_str());
}

void writeAtomically(const std::string& path,
                     const std::function<void(const std::string&)>& write) {
  checkWritable(path);
  const std::string tmp = tempNameFor(path);
  try {
    write(tmp);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throwError(ErrorCode::kIo, "cannot write output '" + path + "': " + ec.message());
  }
}

}  // namespace sfcarve
