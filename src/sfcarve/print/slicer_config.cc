// Reading a slicer's settings into PrintSettings: PrusaSlicer's .ini keys or Cura's setting
// names (print_model.h, readSlicerConfig).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "sfcarve/core/error.h"
#include "sfcarve/print/print_model.h"

namespace sfcarve {
namespace {

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

[[noreturn]] void badValue(const std::string& path, const std::string& key,
                           const std::string& value) {
  throwError(ErrorCode::kBadInput,
             "slicer config '" + path + "': cannot read " + key + " = '" + value + "'");
}

double number(const std::string& path, const std::string& key, const std::string& value) {
  std::istringstream in(value);
  double x = 0.0;
  if (!(in >> x) || !(in >> std::ws).eof() || !std::isfinite(x)) badValue(path, key, value);
  return x;
}

int integer(const std::string& path, const std::string& key, const std::string& value) {
  const double x = number(path, key, value);
  if (x != std::floor(x) || std::abs(x) > 1e6) badValue(path, key, value);
  return int(x);
}

// A PrusaSlicer width: "0" = default (returns 0), "0.45" mm, "112.5%" of the layer height.
double width(const std::string& path, const std::string& key, const std::string& value,
             double layer_height) {
  if (!value.empty() && value.back() == '%')
    return number(path, key, value.substr(0, value.size() - 1)) / 100.0 * layer_height;
  return number(path, key, value);
}

using Values = std::vector<std::pair<std::string, std::string>>;

void applyPrusa(const Values& values, const std::string& path, PrintSettings* ps) {
  std::string perimeter_width, general_width, first_layer;
  for (const auto& [key, value] : values) {
    if (key == "fill_density") {
      const bool pct = !value.empty() && value.back() == '%';
      const double x = number(path, key, pct ? value.substr(0, value.size() - 1) : value);
      ps->infill_fraction = pct ? x / 100.0 : x;
    } else if (key == "perimeters") {
      ps->perimeters = integer(path, key, value);
    } else if (key == "top_solid_layers") {
      ps->top_solid_layers = integer(path, key, value);
    } else if (key == "bottom_solid_layers") {
      ps->bottom_solid_layers = integer(path, key, value);
    } else if (key == "layer_height") {
      ps->layer_height_mm = number(path, key, value);
    } else if (key == "fill_pattern") {
      ps->fill_pattern = value;
    } else if (key == "first_layer_height") {
      first_layer = value;
    } else if (key == "perimeter_extrusion_width") {
      perimeter_width = value;
    } else if (key == "extrusion_width") {
      general_width = value;
    }
  }
  // A percentage is of the layer height.
  if (!first_layer.empty())
    ps->first_layer_height_mm = width(path, "first_layer_height", first_layer, ps->layer_height_mm);
  // PrusaSlicer: perimeter_extrusion_width, else extrusion_width, else 1.125 x nozzle (the
  // value already in *ps). Percentages are of the layer height.
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"perimeter_extrusion_width",
                                                                       perimeter_width},
                                   {"extrusion_width", general_width}}) {
    if (value.empty()) continue;
    const double w = width(path, key, value, ps->layer_height_mm);
    if (w < 0.0) badValue(path, key, value);
    if (w > 0.0) {
      ps->extrusion_width_mm = w;
      break;
    }
  }
}

// Cura's names; the engine reads the resolved values only (a GUI formula "=..." is refused).
void applyCura(const Values& values, const std::string& path, PrintSettings* ps) {
  double line_width = 0.0, wall_width = 0.0, infill_width = 0.0, distance = -1.0;
  for (const auto& [key, value] : values) {
    if (!value.empty() && value[0] == '=')
      throwError(ErrorCode::kBadInput, "slicer config '" + path + "': " + key + " = '" + value +
                                           "' is a formula: give its resolved value (the Cura "
                                           "engine does not evaluate the GUI's formulas)");
    if (key == "layer_height") ps->layer_height_mm = number(path, key, value);
    else if (key == "layer_height_0") ps->first_layer_height_mm = number(path, key, value);
    else if (key == "wall_line_count") ps->perimeters = integer(path, key, value);
    else if (key == "top_layers") ps->top_solid_layers = integer(path, key, value);
    else if (key == "bottom_layers") ps->bottom_solid_layers = integer(path, key, value);
    else if (key == "infill_pattern") ps->fill_pattern = value;
    else if (key == "line_width") line_width = number(path, key, value);
    else if (key == "wall_line_width" || key == "wall_line_width_x")
      wall_width = number(path, key, value);
    else if (key == "infill_line_width") infill_width = number(path, key, value);
    else if (key == "infill_line_distance") distance = number(path, key, value);
    else if (key == "infill_sparse_density")
      ps->infill_fraction = number(path, key, value) / 100.0;
  }
  if (wall_width > 0.0) ps->extrusion_width_mm = wall_width;
  else if (line_width > 0.0) ps->extrusion_width_mm = line_width;
  // The engine lays its lines infill_line_distance apart whatever the density says.
  if (distance >= 0.0) {
    const double w = infill_width > 0.0 ? infill_width : line_width > 0.0 ? line_width : 0.4;
    ps->infill_fraction = distance > 0.0 ? curaInfillFraction(ps->fill_pattern, w, distance) : 0.0;
  }
}

}  // namespace

void applySlicerSettings(const Values& values, const std::string& source, PrintSettings* ps) {
  if (ps->cura()) applyCura(values, source, ps);
  else applyPrusa(values, source, ps);
}

void readSlicerConfig(const std::string& path, PrintSettings* ps) {
  std::ifstream f(path);
  if (!f) throwError(ErrorCode::kBadInput, "cannot read slicer config '" + path + "'");
  Values values;
  std::string line;
  while (std::getline(f, line)) {
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#' || t[0] == ';' || t[0] == '[') continue;
    const size_t eq = t.find('=');
    if (eq == std::string::npos) continue;
    values.emplace_back(trim(t.substr(0, eq)), trim(t.substr(eq + 1)));
  }
  applySlicerSettings(values, path, ps);
}

}  // namespace sfcarve
