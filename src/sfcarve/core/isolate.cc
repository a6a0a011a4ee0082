#include "sfcarve/core/isolate.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>

#include "sfcarve/core/error.h"

namespace sfcarve {

void probeInChildProcess(const std::string& path, const std::string& what,
                         const std::function<void()>& probe, unsigned timeout_seconds,
                         const RunContext& run) {
  const pid_t pid = ::fork();
  if (pid < 0) return;
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    if (null >= 0) {
      ::dup2(null, 1);
      ::dup2(null, 2);
    }
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    ::alarm(timeout_seconds);
    try {
      probe();
    } catch (...) {
      ::_exit(3);
    }
    ::_exit(0);
  }
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  run.throwIfCancelled();
  // The child exits 0 (read) or 3 (the reader threw: the parent's own read reports it); any
  // other exit is a crash too (a sanitizer build ends a crashing child with exit 1, not a
  // signal).
  if (WIFEXITED(st) && WEXITSTATUS(st) != 0 && WEXITSTATUS(st) != 3)
    throwError(ErrorCode::kBadInput, "cannot read '" + path + "': " + what +
                                         " is corrupt (its reader crashed on it: exit " +
                                         std::to_string(WEXITSTATUS(st)) + ")");
  if (WIFSIGNALED(st)) {
    const int sig = WTERMSIG(st);
    throwError(ErrorCode::kBadInput,
               "cannot read '" + path + "': " + what + " is corrupt (" +
                   (sig == SIGALRM ? std::string("its reader did not finish")
                                   : "its reader crashed on it: " + std::string(strsignal(sig))) +
                   ")");
  }
}

}  // namespace sfcarve
