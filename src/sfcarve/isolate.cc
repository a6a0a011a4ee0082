#include "sfcarve/isolate.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>

#include "sfcarve/error.h"

namespace sfcarve {

void probeInChildProcess(const std::string& path, const std::string& what,
                         const std::function<void()>& probe, unsigned timeout_seconds) {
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
