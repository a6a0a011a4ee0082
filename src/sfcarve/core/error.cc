#include "sfcarve/core/error.h"

#include <csignal>

#include "sfcarve/core/cancel.h"

namespace sfcarve {

int exitCode(ErrorCode code) {
  switch (code) {
    case ErrorCode::kBadInput:
    case ErrorCode::kBadOptions:
    case ErrorCode::kIo:
      return kExitBadInput;
    case ErrorCode::kGoalNotReached:
      return kExitGoalNotReached;
    case ErrorCode::kInternal:
      return kExitInternal;
    case ErrorCode::kCancelled:
      return 128 + (cancelSignal() > 0 ? cancelSignal() : SIGINT);
  }
  return kExitInternal;  // a value cast from outside the enum
}

void throwError(ErrorCode code, const std::string& message, const std::string& option) {
  throw Error(code, message, option);
}

}  // namespace sfcarve
