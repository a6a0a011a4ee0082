#include "sfcarve/core/run_context.h"

#include <unistd.h>

#include <csignal>
#include <limits>
#include <utility>

#include "sfcarve/core/error.h"

namespace sfcarve {

double WorkProgress::secondsLeft() const {
  if (done <= 0) return std::numeric_limits<double>::infinity();
  return seconds * double(total - done) / double(done);
}

RunContext::RunContext(ProgressSink sink, double work_interval_s)
    : sink_(std::move(sink)), work_interval_s_(work_interval_s) {}

void RunContext::requestCancel(int signal_number) noexcept {
  int expected = 0;
  cancel_.compare_exchange_strong(expected, signal_number != 0 ? signal_number : -1);
}

bool RunContext::cancelRequested() const noexcept {
  return cancel_.load(std::memory_order_relaxed) != 0;
}

int RunContext::cancelSignal() const noexcept {
  const int s = cancel_.load(std::memory_order_relaxed);
  return s > 0 ? s : 0;
}

void RunContext::throwIfCancelled() const {
  const int s = cancel_.load(std::memory_order_relaxed);
  if (s == 0) return;
  const std::string name = s == SIGINT ? "SIGINT" : s == SIGTERM ? "SIGTERM"
                                                  : s > 0 ? "signal " + std::to_string(s)
                                                          : "a cancel request";
  throw CancelledError(s > 0 ? s : 0,
                       "interrupted by " + name + "; no partial output was kept");
}

void RunContext::resetCancel() noexcept { cancel_.store(0); }

void RunContext::setProgressSink(ProgressSink sink, double work_interval_s) {
  sink_ = std::move(sink);
  work_interval_s_ = work_interval_s;
}

void RunContext::report(const ProgressEvent& event) const {
  if (sink_) sink_(event);
}

void RunContext::progress(const std::string& line) const {
  if (!sink_) return;
  ProgressEvent e;
  e.kind = ProgressEvent::Kind::kLine;
  e.text = line;
  sink_(e);
}

void RunContext::stageTime(const std::string& stage, double seconds) const {
  if (!sink_) return;
  ProgressEvent e;
  e.kind = ProgressEvent::Kind::kStage;
  e.text = stage;
  e.seconds = seconds;
  sink_(e);
}

void RunContext::addTemporary(const std::string& path) const {
  std::lock_guard<std::mutex> lock(files_mu_);
  files_.insert(path);
}

void RunContext::removeTemporary(const std::string& path) const {
  std::lock_guard<std::mutex> lock(files_mu_);
  files_.erase(path);
}

std::vector<std::string> RunContext::temporaries() const {
  std::lock_guard<std::mutex> lock(files_mu_);
  return std::vector<std::string>(files_.begin(), files_.end());
}

std::unique_lock<std::mutex> RunContext::lockTemporaries() const {
  return std::unique_lock<std::mutex>(files_mu_);
}

void RunContext::removeTemporaryFilesAndLock() const {
  files_mu_.lock();  // deliberately never unlocked
  for (const auto& p : files_) ::unlink(p.c_str());
  files_.clear();
}

WorkMeter::WorkMeter(const RunContext& run, std::string stage, std::string unit, int64_t total,
                     bool total_is_bound)
    : run_(run),
      t0_(std::chrono::steady_clock::now()),
      last_(t0_),
      interval_s_(run.workInterval()),
      active_(run.reportsProgress() && total > 0) {
  base_.stage = std::move(stage);
  base_.unit = std::move(unit);
  base_.total = total;
  base_.total_is_bound = total_is_bound;
}

void WorkMeter::add(int64_t n) {
  const int64_t done = done_.fetch_add(n) + n;
  if (!active_) return;
  std::unique_lock<std::mutex> lock(mu_, std::try_to_lock);
  if (!lock.owns_lock()) return;  // another thread is reporting
  const auto now = std::chrono::steady_clock::now();
  const double since_start = std::chrono::duration<double>(now - t0_).count();
  const double since_last = std::chrono::duration<double>(now - last_).count();
  if (since_start < interval_s_ || (reported_ && since_last < interval_s_) ||
      done >= base_.total)
    return;
  reported_ = true;
  last_ = now;
  ProgressEvent e;
  e.kind = ProgressEvent::Kind::kWork;
  e.text = base_.stage;
  e.work = base_;
  e.work.done = done;
  e.work.seconds = since_start;
  run_.report(e);
}

}  // namespace sfcarve
