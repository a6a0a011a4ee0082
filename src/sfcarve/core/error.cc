#include "sfcarve/core/error.h"

#include <csignal>


namespace sfcarve {

int exitCode(ErrorCode code) {
  switch (code) {
    case ErrorCode::kBadInput:
    case ErrorCode::kBadOptions:
    case ErrorCode::kIo:
    case ErrorCode::kNothingToCarve:
      return kExitBadInput;
    case ErrorCode::kInternal:
      return kExitInternal;
    case ErrorCode::kCancelled:
      return 128 + SIGINT;
  }
  return kExitInternal;  // a value cast from outside the enum
}

int exitCode(const Error& e) {
  if (const auto* c = dynamic_cast<const CancelledError*>(&e))
    return 128 + (c->signal() > 0 ? c->signal() : SIGINT);
  return exitCode(e.code());
}

void throwError(ErrorCode code, const std::string& message, const std::string& option) {
  throw Error(code, message, option);
}

}  // namespace sfcarve
