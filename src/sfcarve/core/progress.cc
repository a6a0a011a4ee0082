#include "sfcarve/core/progress.h"

#include <limits>
#include <utility>

namespace sfcarve {
namespace {

WorkProgressSink& sink() {
  static WorkProgressSink s;
  return s;
}
double g_interval_s = 1.0;

}  // namespace

double WorkProgress::secondsLeft() const {
  if (done <= 0) return std::numeric_limits<double>::infinity();
  return seconds * double(total - done) / double(done);
}

void setWorkProgressSink(WorkProgressSink s, double interval_s) {
  sink() = std::move(s);
  g_interval_s = interval_s;
}

WorkMeter::WorkMeter(std::string stage, std::string unit, int64_t total, bool total_is_bound)
    : t0_(std::chrono::steady_clock::now()),
      last_(t0_),
      interval_s_(g_interval_s),
      active_(bool(sink()) && total > 0) {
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
  WorkProgress p = base_;
  p.done = done;
  p.seconds = since_start;
  sink()(p);
}

}  // namespace sfcarve
