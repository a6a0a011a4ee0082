#include "cli_signals.h"

#include <semaphore.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <ctime>
#include <thread>

namespace sfcarve::cli {
namespace {

// The CLI's run context, for the handler and the watchdog (front-end state: the library has
// none). Set once by installSignalHandlers before the handlers are installed.
RunContext* g_run = nullptr;
sem_t g_wake;  // posted by the handler (sem_post is async-signal-safe)
constexpr long kGraceNs = 700L * 1000 * 1000;

void onSignal(int sig) {
  const int saved = errno;
  g_run->requestCancel(sig);  // one lock-free compare-exchange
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
  g_run->removeTemporaryFilesAndLock();
  static const char kMsg[] = "sfcarve: error: interrupted; no partial output was kept\n";
  const ssize_t ignored = ::write(2, kMsg, sizeof kMsg - 1);
  (void)ignored;
  const int sig = g_run->cancelSignal();
  ::_exit(128 + (sig > 0 ? sig : SIGINT));
}

}  // namespace

void installSignalHandlers(RunContext* run) {
  if (g_run) return;
  g_run = run;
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
