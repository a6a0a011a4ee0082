// Errors callers can expect, and the one mapping from error categories to CLI exit codes.
#pragma once
#include <stdexcept>
#include <string>
#include <utility>

namespace sfcarve {

// Exit codes of the sfcarve CLI (README, `sfcarve --help`).
inline constexpr int kExitOk = 0;
inline constexpr int kExitCheckFailed = 1;     // `verify`: a check failed
inline constexpr int kExitBadInput = 2;        // bad input file, options/usage or output path
inline constexpr int kExitGoalNotReached = 3;  // `carve`: the goal cannot be reached by carving
inline constexpr int kExitInternal = 4;        // internal error (a bug, out of memory)
// 128 + N stays reserved for termination by signal N (130 SIGINT, 143 SIGTERM), as shells
// report it; no other code may use that range.

// What went wrong, as distinct categories; exitCode() maps them to exit codes.
enum class ErrorCode : int {
  kBadInput = 1,    // unreadable / malformed / degenerate input file
  kBadOptions,      // an option value outside its documented range, or bad usage
  kIo,              // output cannot be written
  kInternal,        // a broken invariant: a bug
  kCancelled,       // stopped by RunContext::requestCancel() (run_context.h): SIGINT / SIGTERM
                    // in the CLI; thrown as CancelledError (below)
  // The model leaves nothing to carve: a base cut removes all of it, the shell is thicker than
  // the model, or no lattice cell fits inside the eroded interior. The base-cut search
  // (base_cut_search.h) treats exactly this as "no result at this depth".
  kNothingToCarve,
};
// A goal that carving cannot reach is not an error: carve() reports it in
// CarveResult::goal_reached, and the CLI exits kExitGoalNotReached (3) after writing the results.

// The mapping: kBadInput, kBadOptions, kIo, kNothingToCarve -> kExitBadInput (2); kInternal (and
// any value outside the enum) -> kExitInternal (4); kCancelled -> 130 (128 + SIGINT: the signal
// is not known from the code alone; exitCode(const Error&) uses the error's).
int exitCode(ErrorCode code);

// Messages name options by their qualified field ("CarveOptions::t_min_mm"), never by a flag,
// and only fields the CLI has a flag for (cli_test checks; others are described in words);
// `option` optionally names the field the error is about (the CLI prints "--tmin: ...").
class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message, std::string option = {})
      : std::runtime_error(message), code_(code), option_(std::move(option)) {}
  ErrorCode code() const { return code_; }
  const std::string& option() const { return option_; }  // "" = none

 private:
  ErrorCode code_;
  std::string option_;
};

// The error RunContext::throwIfCancelled() throws: code kCancelled, and the signal that asked
// for the cancel (0 when none was named).
class CancelledError : public Error {
 public:
  CancelledError(int signal_number, const std::string& message)
      : Error(ErrorCode::kCancelled, message), signal_(signal_number) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

// exitCode(e.code()), except for a CancelledError: 128 + its signal (130 SIGINT, 143 SIGTERM;
// 130 when no signal was named).
int exitCode(const Error& e);

[[noreturn]] void throwError(ErrorCode code, const std::string& message,
                             const std::string& option = {});

}  // namespace sfcarve
