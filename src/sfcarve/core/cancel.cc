#include "sfcarve/core/cancel.h"

#include <atomic>
#include <csignal>
#include <string>

#include "sfcarve/core/error.h"

namespace sfcarve {
namespace {

// 0 = not cancelled, otherwise the signal number (or -1 for a request without a signal).
std::atomic<int> g_cancel{0};
static_assert(std::atomic<int>::is_always_lock_free, "requestCancel must be signal-safe");

}  // namespace

void requestCancel(int signal_number) {
  int expected = 0;
  g_cancel.compare_exchange_strong(expected, signal_number != 0 ? signal_number : -1);
}

bool cancelRequested() { return g_cancel.load(std::memory_order_relaxed) != 0; }

int cancelSignal() {
  const int s = g_cancel.load(std::memory_order_relaxed);
  return s > 0 ? s : 0;
}

void throwIfCancelled() {
  const int s = g_cancel.load(std::memory_order_relaxed);
  if (s == 0) return;
  const std::string name = s == SIGINT ? "SIGINT" : s == SIGTERM ? "SIGTERM"
                                                  : s > 0 ? "signal " + std::to_string(s)
                                                          : "a cancel request";
  throwError(ErrorCode::kCancelled, "interrupted by " + name + "; no partial output was kept");
}

void resetCancel() { g_cancel.store(0); }

}  // namespace sfcarve
