// The slicer settings a carved model is meant to be printed with.
//
// One struct shared by the mass model (which needs to know how much of the interior the
// slicer fills) and the 3MF writer (which carries the same values to the slicer, so what is
// printed is what was optimised). Header only, no dependencies beyond the standard library.
//
// Units: millimetres; fractions in [0, 1]. Names of the PrusaSlicer 2.5 configuration keys
// each field is written as are given in brackets, Cura's setting names in braces.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <string>

namespace sfcarve {

struct PrintSettings {
  // The slicer whose rules the mass model follows (print_model.h): "prusaslicer" (PrusaSlicer
  // 2.5) or "cura" (CuraEngine 4.13).
  std::string slicer = "prusaslicer";
  // Sparse infill density of the interior, [0, 1]; 1 = solid (the model the optimizer uses
  // today). [fill_density, written as a percentage, e.g. "100%"]
  double infill_fraction = 1.0;
  // {infill_sparse_density; in the engine: line_width x lines per layer / infill_line_distance}
  // Number of perimeter loops (walls) around every contour, [0, 100]. [perimeters]
  // {wall_line_count}
  int perimeters = 2;
  // Width of one extrusion line, mm, (0, 10]. Shell thickness in xy is about
  // perimeters * extrusion_width_mm. [extrusion_width] {line_width}
  double extrusion_width_mm = 0.45;
  // Number of solid layers under top and above bottom surfaces, [0, 1000].
  // [top_solid_layers, bottom_solid_layers] {top_layers, bottom_layers}
  int top_solid_layers = 3;
  int bottom_solid_layers = 3;
  // Layer height, mm, (0, 10]. [layer_height] {layer_height}
  double layer_height_mm = 0.2;
  // First layer height, mm, (0, 10]: the ground contact is the model's section at half of it
  // (carve.h, contactHeightMm), the section the slicer prints as the first layer. PrusaSlicer
  // 2.5's default 0.35 mm; Cura's (its Creality "standard" profile) 0.2 mm.
  // [first_layer_height] {layer_height_0}
  double first_layer_height_mm = 0.35;
  // Infill pattern name as PrusaSlicer spells it. At a fraction of 1 PrusaSlicer accepts only
  // patterns that can fill solid (rectilinear, alignedrectilinear, concentric, hilbertcurve,
  // archimedeanchords, octagramspiral): "The selected fill pattern is not supposed to work at
  // 100% density" otherwise (its default, "stars", is one of those). "rectilinear" is always
  // fine.
  // [fill_pattern] With slicer "cura" one of Cura's names {infill_pattern}: grid, lines, ...
  std::string fill_pattern = "rectilinear";
  bool cura() const { return slicer == "cura"; }
  // The section the slicer prints as the first layer, mm above the lowest point: half the
  // first layer's height (the ground contact of carve and verify, body.h section rule).
  double contactHeightMm() const { return 0.5 * first_layer_height_mm; }

  // Infill density as PrusaSlicer writes it: "100%", "20%", "12.5%" (at most 6 significant
  // digits, no trailing zeros).
  std::string fillDensityPercent() const;

  bool IsValid(std::string* error) const;
};

inline std::string PrintSettings::fillDensityPercent() const {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g%%", infill_fraction * 100.0);
  return buf;
}

inline bool PrintSettings::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "print settings: " + m;
    return false;
  };
  if (!(infill_fraction >= 0.0 && infill_fraction <= 1.0))
    return fail("infill fraction must be in [0, 1]");
  if (perimeters < 0 || perimeters > 100) return fail("perimeters must be in [0, 100]");
  if (!(extrusion_width_mm > 0.0 && extrusion_width_mm <= 10.0))
    return fail("extrusion width must be in (0, 10] mm");
  if (top_solid_layers < 0 || top_solid_layers > 1000 || bottom_solid_layers < 0 ||
      bottom_solid_layers > 1000)
    return fail("solid layers must be in [0, 1000]");
  if (!(layer_height_mm > 0.0 && layer_height_mm <= 10.0))
    return fail("layer height must be in (0, 10] mm");
  if (!(first_layer_height_mm > 0.0 && first_layer_height_mm <= 10.0))
    return fail("first layer height must be in (0, 10] mm");
  if (slicer != "prusaslicer" && slicer != "cura")
    return fail("unknown slicer '" + slicer + "' (prusaslicer or cura)");
  if (cura()) {
    static const char* const kCuraPatterns[] = {
        "grid",  "lines",   "triangles", "trihexagon", "cubic",    "cubicsubdiv", "tetrahedral",
        "quarter_cubic", "concentric", "zigzag", "cross", "cross_3d", "gyroid", "lightning"};
    if (std::find(std::begin(kCuraPatterns), std::end(kCuraPatterns), fill_pattern) ==
        std::end(kCuraPatterns))
      return fail("unknown Cura infill pattern '" + fill_pattern + "'");
    return true;
  }
  static const char* const kPatterns[] = {
      "rectilinear",   "alignedrectilinear", "grid",         "triangles",      "stars",
      "cubic",         "line",               "concentric",   "honeycomb",      "3dhoneycomb",
      "gyroid",        "hilbertcurve",       "archimedeanchords", "octagramspiral",
      "adaptivecubic", "supportcubic",       "lightning"};
  if (std::find(std::begin(kPatterns), std::end(kPatterns), fill_pattern) == std::end(kPatterns))
    return fail("unknown fill pattern '" + fill_pattern + "'");
  static const char* const kSolidPatterns[] = {"rectilinear",       "alignedrectilinear",
                                               "concentric",        "hilbertcurve",
                                               "archimedeanchords", "octagramspiral"};
  if (infill_fraction >= 1.0 &&
      std::find(std::begin(kSolidPatterns), std::end(kSolidPatterns), fill_pattern) ==
          std::end(kSolidPatterns))
    return fail("fill pattern '" + fill_pattern + "' cannot fill solid (PrusaSlicer refuses it "
                "at 100% density)");
  return true;
}

}  // namespace sfcarve
