// printf-style formatting into a std::string (shared by the verify and G-code reports).
#pragma once
#include <string>

namespace sfcarve {

// printf-style formatting into a string; the result is cut at 1023 characters.
std::string formatText(const char* format, ...) __attribute__((format(printf, 1, 2)));

}  // namespace sfcarve
