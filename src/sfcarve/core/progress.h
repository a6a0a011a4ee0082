// Work progress of the long stages, for a front end's progress lines (the library prints
// nothing). One process-wide sink, like the cancel flag (cancel.h): the CLI installs one when
// stderr is a terminal or SFCARVE_PROGRESS=1. A stage with a known amount of work (solver
// iterations, refine passes, void colours, the shell's distance field) counts it on a
// WorkMeter; the meter calls the sink at most once a second, and only once the stage has run
// for a second. Never for the last unit: the stage's own end line follows.
#pragma once
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>

namespace sfcarve {

struct WorkProgress {
  std::string stage;     // e.g. "voids"
  std::string unit;      // e.g. "colours"
  int64_t done = 0;      // units done so far
  int64_t total = 0;     // units of the stage (> 0)
  bool total_is_bound = false;  // total is an upper bound (the stage may stop earlier)
  double seconds = 0.0;  // since the stage started
  // Seconds left at the rate so far: seconds * (total - done) / done (infinity when done = 0).
  double secondsLeft() const;
};

using WorkProgressSink = std::function<void(const WorkProgress&)>;

// Installs the process-wide sink (nullptr: none). Not thread-safe against running meters:
// call it before the pipeline starts. `interval_s`: a meter reports once its stage has run
// that long, then at most once per interval (1 s; 0 reports every unit, for tests).
void setWorkProgressSink(WorkProgressSink sink, double interval_s = 1.0);

// Counts a stage's work; thread-safe add(). Does nothing when no sink is installed.
class WorkMeter {
 public:
  WorkMeter(std::string stage, std::string unit, int64_t total, bool total_is_bound = false);
  void add(int64_t n = 1);

 private:
  WorkProgress base_;
  std::chrono::steady_clock::time_point t0_, last_;
  std::atomic<int64_t> done_{0};
  std::mutex mu_;
  double interval_s_ = 1.0;
  bool active_ = false;
  bool reported_ = false;
};

}  // namespace sfcarve
