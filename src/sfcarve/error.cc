#include "sfcarve/error.h"

namespace sfcarve {
void throwError(ErrorCode code, const std::string& message) { throw Error(code, message); }
}  // namespace sfcarve
