// Errors callers can expect, with the exit code the CLI maps them to.
#pragma once
#include <stdexcept>
#include <string>

namespace sfcarve {

// Exit codes of the CLI (docs/cli.md): 0 ok, 1 a check failed, 2 bad input or usage,
// 3 goal not reachable, 4 internal error.
enum class ErrorCode : int {
  kBadInput = 2,    // unreadable / malformed / degenerate input file
  kBadOptions = 2,  // an option value outside its documented range
  kIo = 2,          // output cannot be written
  kInternal = 4,
};

class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message)
      : std::runtime_error(message), code_(code) {}
  ErrorCode code() const { return code_; }
  int exitCode() const { return static_cast<int>(code_); }

 private:
  ErrorCode code_;
};

[[noreturn]] void throwError(ErrorCode code, const std::string& message);

}  // namespace sfcarve
