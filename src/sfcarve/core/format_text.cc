#include "sfcarve/core/format_text.h"

#include <cstdarg>
#include <cstdio>

namespace sfcarve {

std::string formatText(const char* f, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  return buf;
}

}  // namespace sfcarve
