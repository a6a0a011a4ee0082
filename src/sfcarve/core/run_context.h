// The state one run of the pipeline shares with its caller: cancellation, progress and the
// temporary files in flight. Passed explicitly to every long stage, the way OpenVDB's tools take
// an interrupter; the library holds no state of its own.
//
// A front end owns one RunContext: its signal handler calls requestCancel(), its progress sink
// prints the stage lines and work counts, and on a hard stop it removes the temporaries
// (removeTemporaryFilesAndLock). A library caller that wants none of this passes nothing: every
// stage defaults to a fresh RunContext, which is never cancelled and reports to no one.
//
// The stages poll throwIfCancelled() once per outer-loop iteration (it throws CancelledError,
// error.h, code kCancelled) and report through progress() / stageTime() / WorkMeter.
#pragma once
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <set>
#include <string>
#include <vector>

namespace sfcarve {

// The work count of a stage with a known amount of work (solver iterations, refine passes, void
// colours, the shell's distance field in percent).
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

// One progress event, of one of three kinds:
//   kLine:  a stage line, `text` ("iteration 1: dithering", "base cut 0.300 mm: ...");
//   kStage: a stage finished, `text` its name ("read", "shell", "lattice") and `seconds` its
//           wall time;
//   kWork:  a stage's work so far, `work` (WorkMeter: at most once per interval, see below).
struct ProgressEvent {
  enum class Kind { kLine, kStage, kWork };
  Kind kind = Kind::kLine;
  std::string text;
  double seconds = 0.0;
  WorkProgress work;
};

// Receives every progress event of a run. Called from the stage's threads (a WorkMeter's from
// any worker, one call at a time per meter): it must be thread-safe and must not throw, except
// to abort the run (the exception propagates out of the stage).
using ProgressSink = std::function<void(const ProgressEvent&)>;

class RunContext {
 public:
  // Not cancelled, no progress sink, no temporaries.
  RunContext() = default;
  // `work_interval_s`: a WorkMeter reports once its stage has run that long, then at most once
  // per interval (1 s; 0 reports every unit but the last, for tests).
  explicit RunContext(ProgressSink sink, double work_interval_s = 1.0);
  RunContext(const RunContext&) = delete;
  RunContext& operator=(const RunContext&) = delete;

  // ---- Cancellation.
  // Sets the cancel state; `signal_number` (e.g. SIGINT, 0 for none) is kept for the exit code.
  // The first request wins. Async-signal-safe (one lock-free compare-exchange).
  void requestCancel(int signal_number = 0) noexcept;
  bool cancelRequested() const noexcept;
  // The signal number of the first request (0 when none was named or nothing was requested).
  int cancelSignal() const noexcept;
  // Throws CancelledError ("interrupted by SIGINT; no partial output was kept") once
  // cancelRequested(). One relaxed atomic load when not cancelled.
  void throwIfCancelled() const;
  // Clears the cancel state (tests, or a front end that handled the cancel and goes on).
  void resetCancel() noexcept;

  // ---- Progress.
  // Replaces the sink. Not thread-safe against running stages: call it before they start.
  void setProgressSink(ProgressSink sink, double work_interval_s = 1.0);
  bool reportsProgress() const { return bool(sink_); }
  double workInterval() const { return work_interval_s_; }
  void report(const ProgressEvent& event) const;
  void progress(const std::string& line) const;                 // a kLine event
  void stageTime(const std::string& stage, double seconds) const;  // a kStage event

  // ---- Temporary files (atomic_file.h): the files not final yet, removed on a hard stop.
  void addTemporary(const std::string& path) const;
  void removeTemporary(const std::string& path) const;
  std::vector<std::string> temporaries() const;  // the registered files, sorted
  // Held while a temporary is renamed into place (atomic_file.h), so that no rename can run
  // while or after removeTemporaryFilesAndLock() removes the temporaries.
  std::unique_lock<std::mutex> lockTemporaries() const;
  // Removes every registered temporary and keeps the registry locked for good, so no rename
  // can follow: for a front end that ends the process right after (a signal watchdog). The
  // context must outlive that (the CLI's is never destroyed).
  void removeTemporaryFilesAndLock() const;

 private:
  // 0 = not cancelled, otherwise the signal number (-1 for a request without a signal).
  std::atomic<int> cancel_{0};
  static_assert(std::atomic<int>::is_always_lock_free, "requestCancel must be signal-safe");
  ProgressSink sink_;
  double work_interval_s_ = 1.0;
  // The registry changes while stages run (const methods: a stage may register files but not
  // reconfigure the context); the mutex also guards every rename into place.
  mutable std::mutex files_mu_;
  mutable std::set<std::string> files_;
};

// Counts a stage's work for the run's progress sink (a kWork event at most once per interval,
// once the stage has run an interval; never for the last unit: the stage's end line follows).
// Thread-safe add(). Does nothing when the run has no sink.
class WorkMeter {
 public:
  WorkMeter(const RunContext& run, std::string stage, std::string unit, int64_t total,
            bool total_is_bound = false);
  void add(int64_t n = 1);

 private:
  const RunContext& run_;
  WorkProgress base_;
  std::chrono::steady_clock::time_point t0_, last_;
  std::atomic<int64_t> done_{0};
  std::mutex mu_;
  double interval_s_ = 1.0;
  bool active_ = false;
  bool reported_ = false;
};

}  // namespace sfcarve
