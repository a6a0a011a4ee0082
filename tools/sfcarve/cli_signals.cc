#include "cli_signals.h"

#include <semaphore.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <ctime>
#include <thread>

#include "sfcarve/core/atomic_file.h"
#include "sfcarve/core/cancel.h"

namespace sfcarve::cli {
namespace {

sem_t g_wake;  // posted by the handler (sem_post is async-signal-safe)
constexpr long kGraceNs = 700L * 1000 * 1000;

void onSignal(int sig) {
  const int saved = errno;
  requestCancel(sig);
  sem_post(&g_wake);
  errno = saved;
}

void watchdog() {
  while (sem_wait(&g_wake) != 0) {
  }
  timespec until{};
  clock_gettime(CLOCK_REALTIME, &until);
  until.tv_nsec += kGraceNs;
  if (until.tv_nsec >= 1000000000L) {
    until.tv_sec += 1;
    until.tv_nsec -= 1000000000L;
  }
  // The pipeline normally unwinds and exits by itself within the grace time; a second signal
  // (or the end of the grace time) ends it here.
  while (sem_timedwait(&g_wake, &until) != 0 && errno == EINTR) {
  }
  removeTemporaryFilesAndLock();
  static const char kMsg[] = "sfcarve: error: interrupted; no partial output was kept\n";
  const ssize_t ignored = ::write(2, kMsg, sizeof kMsg - 1);
  (void)ignored;
  const int sig = cancelSignal();
  ::_exit(128 + (sig > 0 ? sig : SIGINT));
}

}  // namespace

void installSignalHandlers() {
  static bool installed = false;
  if (installed) return;
  installed = true;
  sem_init(&g_wake, 0, 0);
  std::thread(watchdog).detach();
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

}  // namespace sfcarve::cli
