// A 5 x 7 pixel bitmap font for the labels of the section pictures (section.cc): digits,
// lower-case letters (upper case is drawn as lower case) and a few symbols. Internal to the
// library.
//
// Each glyph is 7 rows of 5 columns packed into 7 bytes, the top row in the most significant
// byte; in a row bit 4 is the leftmost column. Glyphs advance by 6 columns (one blank column
// between them).
#pragma once
#include <cstdint>
#include <cstring>
#include <string>

namespace sfcarve::detail {

constexpr int kGlyphWidth = 5, kGlyphHeight = 7, kGlyphAdvance = 6;
constexpr char kGlyphChars[] = "0123456789abcdefghijklmnopqrstuvwxyz .-()=,%+/:";
// clang-format off
constexpr uint64_t kGlyphs[] = {
    0x0E11131519110E, 0x040C040404040E, 0x0E11010204081F, 0x1F02040201110E,       // '0' '1' '2' '3'
    0x02060A121F0202, 0x1F101E0101110E, 0x0608101E11110E, 0x1F010204080808,       // '4' '5' '6' '7'
    0x0E11110E11110E, 0x0E11110F01020C, 0x00000E010F110F, 0x1010161911111E,       // '8' '9' 'a' 'b'
    0x00000E1010110E, 0x01010D1311110F, 0x00000E111F100E, 0x0609081C080808,       // 'c' 'd' 'e' 'f'
    0x000F11110F010E, 0x10101619111111, 0x04000C0404040E, 0x0200060202120C,       // 'g' 'h' 'i' 'j'
    0x10101214181412, 0x0C04040404040E, 0x00001A15151111, 0x00001619111111,       // 'k' 'l' 'm' 'n'
    0x00000E1111110E, 0x00001E111E1010, 0x00000D130F0101, 0x00001619101010,       // 'o' 'p' 'q' 'r'
    0x00000E100E011E, 0x08081C08080906, 0x0000111111130D, 0x00001111110A04,       // 's' 't' 'u' 'v'
    0x0000111115150A, 0x0000110A040A11, 0x000011110F010E, 0x00001F0204081F,       // 'w' 'x' 'y' 'z'
    0x00000000000000, 0x00000000000C0C, 0x0000001F000000, 0x02040808080402,       // ' ' '.' '-' '('
    0x08040202020408, 0x00001F001F0000, 0x000000000C0408, 0x18190204081303,       // ')' '=' ',' '%'
    0x0004041F040400, 0x00010204081000, 0x000C0C000C0C00,                         // '+' '/' ':'
};
// clang-format on
static_assert(sizeof(kGlyphs) / sizeof(kGlyphs[0]) == sizeof(kGlyphChars) - 1,
              "one glyph per character");

// Whether the pixel (column x, row y from the top) of character c is set; false outside the
// glyph and for a character the font does not have (drawn as a blank). Upper case is drawn as
// lower case.
inline bool glyphPixel(char c, int x, int y) {
  if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
  const char* at = c == '\0' ? nullptr : std::strchr(kGlyphChars, c);
  if (!at || x < 0 || y < 0 || x >= kGlyphWidth || y >= kGlyphHeight) return false;
  const unsigned row = unsigned(kGlyphs[at - kGlyphChars] >> (8 * (kGlyphHeight - 1 - y))) & 0xFF;
  return (row >> (kGlyphWidth - 1 - x)) & 1;
}

// Width in pixels of `text` drawn at integer `scale` (no trailing blank column).
inline int textWidth(const std::string& text, int scale) {
  return text.empty() ? 0 : (int(text.size()) * kGlyphAdvance - 1) * scale;
}

// The scale of the section pictures' labels for an image `width` pixels wide.
inline int labelScale(int width) { return width >= 640 ? 2 : 1; }

}  // namespace sfcarve::detail
