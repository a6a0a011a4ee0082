#include "sfcarve/core/isolate.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <exception>

#include "sfcarve/core/error.h"

namespace sfcarve {

void probeInChildProcess(const std::string& path, const std::string& what,
                         const std::function<void()>& probe, unsigned timeout_seconds,
                         const RunContext& run) {
  // The child's exception message comes back through a pipe (at most kMessage bytes).
  constexpr size_t kMessage = 512;
  int fds[2] = {-1, -1};
  if (::pipe(fds) != 0) return;
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return;
  }
  if (pid == 0) {
    ::close(fds[0]);
    const int null = ::open("/dev/null", O_WRONLY);
    if (null >= 0) {
      ::dup2(null, 1);
      ::dup2(null, 2);
    }
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    ::alarm(timeout_seconds);
    const auto report = [&](const char* m) {
      const size_t n = std::min(std::strlen(m), kMessage);
      if (::write(fds[1], m, n) < 0) {
      }
      ::_exit(3);
    };
    try {
      probe();
    } catch (const std::exception& e) {
      report(e.what());
    } catch (...) {
      report("unknown error");
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string message;
  char buf[kMessage];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n > 0) message.append(buf, size_t(n));
    else if (n == 0 || errno != EINTR) break;
  }
  ::close(fds[0]);
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  run.throwIfCancelled();
  // The child exits 0 (read) or 3 (the reader threw: reported here, and the parent never reads
  // the file itself, since a reader that throws may have corrupted memory before it did); any
  // other exit is a crash too (a sanitizer build ends a crashing child with exit 1, not a
  // signal).
  if (WIFEXITED(st) && WEXITSTATUS(st) == 3)
    throwError(ErrorCode::kBadInput, "cannot read '" + path + "': " + what + " is corrupt: " +
                                         message.substr(0, kMessage));
  if (WIFEXITED(st) && WEXITSTATUS(st) != 0)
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
