// Shared functions of the CLI subcommands (thin layer over the library).
#pragma once
#include <boost/program_options.hpp>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>

#include "cli_logging.h"
#include "sfcarve/core/run_context.h"

namespace sfcarve::cli {

// A number as --help shows its default: "%g" ("0.1"), not the 17 digits Boost prints for a
// double ("0.10000000000000001").
inline std::string shortNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// A double option with a default, shown in --help as shortNumber(dflt).
inline boost::program_options::typed_value<double>* numberValue(double* v, double dflt) {
  return boost::program_options::value(v)->default_value(dflt, shortNumber(dflt));
}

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

// One progress event as a line on stderr:
//   a stage line          "sfcarve: iteration 1: dithering"
//   a stage's time        "sfcarve: read        0.071 s"
//   a work count          "sfcarve: voids 3/8 colours, 4.1 s, about 6 s left" (at most once a
//                         second, for a stage that has run a second); a stage whose amount of
//                         work is a bound (solver iterations, refine passes) says "of at most"
//                         and "at most ... left".
inline void printProgress(const sfcarve::ProgressEvent& e) {
  using Kind = sfcarve::ProgressEvent::Kind;
  if (e.kind == Kind::kLine) {
    std::fprintf(stderr, "sfcarve: %s\n", e.text.c_str());
  } else if (e.kind == Kind::kStage) {
    std::fprintf(stderr, "sfcarve: %-8s %8.3f s\n", e.text.c_str(), e.seconds);
  } else {
    const sfcarve::WorkProgress& p = e.work;
    const double left = p.secondsLeft();
    char eta[64] = "";
    if (std::isfinite(left))
      std::snprintf(eta, sizeof eta, ", %s %.0f s left", p.total_is_bound ? "at most" : "about",
                    std::max(1.0, left));
    std::fprintf(stderr, "sfcarve: %s %lld%s%lld %s, %.1f s%s\n", p.stage.c_str(),
                 static_cast<long long>(p.done), p.total_is_bound ? " of at most " : "/",
                 static_cast<long long>(p.total), p.unit.c_str(), p.seconds, eta);
  }
}

// Sets up what a subcommand prints besides its results: progress lines (printProgress) when
// they are on (progressEnabled()) or `verbose`, and glog's lines (Ceres) only when `verbose`.
inline void setUpOutput(sfcarve::RunContext& run, bool verbose) {
  if (verbose || progressEnabled()) run.setProgressSink(printProgress);
  if (verbose) verboseThirdPartyLogging();
}

struct Stopwatch {
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
};

}  // namespace sfcarve::cli
