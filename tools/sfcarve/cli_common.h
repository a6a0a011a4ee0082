// Shared helpers of the CLI subcommands (thin layer over the library).
#pragma once
#include <tbb/global_control.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>

namespace sfcarve::cli {

// Sets the TBB thread count once for the process (0 = all cores).
inline std::unique_ptr<tbb::global_control> setThreads(int n) {
  if (n <= 0) n = int(std::max(1u, std::thread::hardware_concurrency()));
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                               size_t(n));
}

// Progress lines go to stderr when it is a terminal (or SFCARVE_PROGRESS=1), so scripts and
// tests see only warnings and the one-line error there.
inline bool progressEnabled() {
  const char* env = std::getenv("SFCARVE_PROGRESS");
  if (env) return env[0] == '1';
  return ::isatty(2) != 0;
}

inline void progress(const std::string& msg) {
  if (progressEnabled()) std::fprintf(stderr, "sfcarve: %s\n", msg.c_str());
}

struct Stopwatch {
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
};

}  // namespace sfcarve::cli
