// The CLI's error boundary: every exception a command throws becomes one line on stderr and
// an exit code (error.h). Linked by the `sfcarve` executable and by tests/cli_test.cc.
#pragma once
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "sfcarve/core/error.h"
#include "sfcarve/core/run_context.h"

namespace sfcarve::cli {

// The exit-code paragraph of the usage texts (`sfcarve --help`, `sfcarve carve --help`, ...).
extern const char kExitCodesHelp[];

// Prints "sfcarve: error: MESSAGE" on one line to stderr (newlines become spaces).
void printError(const std::string& message);

// The command-line flag of a library option field ("CarveOptions::t_min_mm" -> "--tmin"), or
// "" when the CLI has no flag for it.
std::string flagForOption(const std::string& option);

// The whole table: (qualified option field, flag) pairs. Every option field a library message
// names must be in it (tests/cli_test.cc scans the library's sources for them).
std::vector<std::pair<std::string, std::string>> optionFlags();

// The message of `e` as the CLI prints it: every qualified option field named in the message
// is replaced by its flag, and when e.option() has a flag the message does not already name,
// "FLAG: " is prefixed ("--shell: the shell (30 mm) is thicker than the model ...").
std::string cliMessage(const Error& e);

// Receives the one-line error message (without the "sfcarve: error: " prefix).
using ErrorSink = std::function<void(const std::string& message)>;

// Runs `body` and returns its exit code. Exceptions are caught here and reported to `sink`
// (null: printError):
//   sfcarve::Error        -> exitCode(e) with cliMessage(e)   (2 or 4; 130 / 143 cancelled)
//   std::bad_alloc        -> kExitInternal (4), "out of memory"
//   other std::exception  -> kExitInternal (4), "internal error: WHAT"
//   anything else         -> kExitInternal (4), "internal error: unknown exception"
// `run` (may be null): the run body worked on. Once it is cancelled, the run ends 128 + its
// signal whatever the body returned or threw (a signal after the last poll: the outputs are
// complete, the exit code says it was interrupted; an error the interruption caused is
// reported as the interruption).
int runGuarded(const std::function<int()>& body, const ErrorSink& sink = nullptr,
               const RunContext* run = nullptr);

}  // namespace sfcarve::cli
