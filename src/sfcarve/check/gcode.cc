// G-code reader and mass properties of the extruded filament (see gcode.h).
#include "sfcarve/check/gcode.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <charconv>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <map>
#include <optional>
#include <set>

#include "sfcarve/check/detail/gcode_labels.h"
#include "sfcarve/core/error.h"
#include "sfcarve/geometry/body.h"
#include "sfcarve/core/format_text.h"

namespace sfcarve {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kDiscPoints = 32;       // the footprint's disc polygon
constexpr double kLayerTol = 1e-4;    // nozzle heights closer than this are one layer, mm

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

// A plain decimal number [+-]digits[.digits] at s[*at]; advances *at.
// No inf/nan/hex. Returns nullopt when no number starts there.
std::optional<double> parseNumber(const std::string& s, size_t* at) {
  size_t i = *at;
  const size_t start = i;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  size_t digits = 0;
  while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++digits;
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++digits;
  }
  if (digits == 0) return std::nullopt;
  // No exponent: "X1E2" is X 1 and E 2 (G-code has no exponents; words may be unspaced).
  // from_chars does not take a leading '+'.
  const size_t from = s[start] == '+' ? start + 1 : start;
  double v = 0.0;
  const auto r = std::from_chars(s.data() + from, s.data() + i, v);
  if (r.ec != std::errc() || r.ptr != s.data() + i) return std::nullopt;
  *at = i;
  return v;
}

// The value after "KEY:" in a comment (PrusaSlicer tags such as ";HEIGHT:0.2"), if numeric.
std::optional<double> tagValue(const std::string& comment, const char* key) {
  const size_t n = std::strlen(key);
  if (comment.compare(0, n, key) != 0) return std::nullopt;
  size_t at = n;
  while (at < comment.size() && comment[at] == ' ') ++at;
  const auto v = parseNumber(comment, &at);
  if (!v || !std::isfinite(*v)) return std::nullopt;
  return v;
}

struct Word {
  char letter;
  double value;
};

using detail::GcodeFlavour;

class Parser {
 public:
  Parser(const GcodeOptions& o, const std::string& source, GcodeFlavour flavour)
      : opt_(o), source_(source), flavour_(flavour) {
    for (const auto& t : o.excluded_types) excluded_.insert(lower(trim(t)));
  }

  void line(const std::string& raw, int number) {
    line_ = number;
    std::string code = raw;
    if (!code.empty() && code.back() == '\r') code.pop_back();
    // ';' comments carry the slicer's tags.
    const size_t semi = code.find(';');
    line_comment_.clear();
    if (semi != std::string::npos) {
      line_comment_ = trim(code.substr(semi + 1));
      comment(line_comment_);
      code.erase(semi);
    }
    // '(' ... ')' comments (RS274); an unclosed one runs to the end of the line.
    for (size_t open; (open = code.find('(')) != std::string::npos;) {
      const size_t close = code.find(')', open);
      code.erase(open, close == std::string::npos ? std::string::npos : close - open + 1);
    }
    const size_t star = code.find('*');  // checksum
    if (star != std::string::npos) code.erase(star);
    code = trim(code);
    if (code.empty() || code == "%") return;
    if (code.find_first_of("{[") != std::string::npos && template_(code)) return;
    command(code);
  }

  GcodeResult finish();

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throwError(ErrorCode::kBadInput,
               "malformed G-code '" + source_ + "':" + std::to_string(line_) + ": " + what);
  }

  // Whether an extrusion here is the object (detail/gcode_labels.h).
  bool counting() const {
    if (opt_.exclude_wipe && in_wipe_) return false;
    switch (flavour_) {
      case GcodeFlavour::kUnlabelled:
      case GcodeFlavour::kSlic3rUnlabelled: return true;
      case GcodeFlavour::kSlic3r: return detail::slic3rCommentIsObject(line_comment_);
      default: return label_open_ && !type_excluded_;
    }
  }

  // A slicer template left unresolved ("Y{machine_depth}", "S[first_layer_temperature]"):
  // an error inside the object's moves, else the line is skipped with a warning (true).
  bool template_(const std::string& code) {
    const size_t open = code.find_first_of("{[");
    const size_t close = code.find(code[open] == '{' ? '}' : ']', open);
    const std::string word =
        code.substr(open, close == std::string::npos ? std::string::npos : close - open + 1);
    if (counting() && flavour_ != GcodeFlavour::kUnlabelled &&
        flavour_ != GcodeFlavour::kSlic3rUnlabelled)
      fail(formatText("the slicer left the template '%s' unresolved in '%s', inside the object's "
                      "moves (fill it in the slicer's printer G-code and slice again)",
                      word.c_str(), code.c_str()));
    if (flavour_ == GcodeFlavour::kUnlabelled || flavour_ == GcodeFlavour::kSlic3rUnlabelled)
      fail(formatText("the slicer left the template '%s' unresolved in '%s' (fill it in the "
                      "slicer's printer G-code and slice again; without feature labels no line "
                      "is known to be outside the object)",
                      word.c_str(), code.c_str()));
    if (++templates_ <= 10)
      warnings_.push_back(formatText("line %d: the slicer left the template '%s' unresolved in "
                                     "'%s'; skipped (outside the object's moves)",
                                     line_, word.c_str(), code.c_str()));
    return true;
  }

  void comment(const std::string& c) {
    if (c.compare(0, 5, "TYPE:") == 0) {
      type_ = lower(trim(c.substr(5)));
      type_excluded_ = excluded_.count(type_) > 0;
      label_open_ = true;
    } else if (flavour_ == GcodeFlavour::kCura && c.compare(0, 13, "TIME_ELAPSED:") == 0) {
      label_open_ = false;  // a layer ends; the end G-code follows the last one
    } else if (c == "WIPE_START") {
      in_wipe_ = true;
    } else if (c == "WIPE_END") {
      in_wipe_ = false;
    } else if (auto h = tagValue(c, "HEIGHT:")) {
      if (*h > 0.0) height_ = *h;
    } else if (auto w = tagValue(c, "WIDTH:")) {
      if (*w > 0.0) width_ = *w;
    } else if (c.compare(0, 17, "filament_diameter") == 0) {
      const size_t eq = c.find('=');
      if (eq != std::string::npos) {
        size_t at = eq + 1;
        while (at < c.size() && c[at] == ' ') ++at;
        const auto d = parseNumber(c, &at);
        if (d && std::isfinite(*d) && *d > 0.0) file_diameter_ = *d;
      }
    }
  }

  void command(const std::string& code) {
    size_t at = 0;
    auto letterAt = [&](size_t i) {
      return i < code.size() && std::isalpha(static_cast<unsigned char>(code[i]));
    };
    if (!letterAt(0)) fail(formatText("unexpected character '%s' where a command should start",
                               printable(code[0]).c_str()));
    // Firmware macros and extended commands (Klipper's EXCLUDE_OBJECT_START NAME=...,
    // PRINT_START, ...): an upper-case name of two or more characters [A-Z0-9_] starting
    // with two letters. They move nothing.
    if (letterAt(1)) {
      size_t k = 0;
      while (k < code.size() && (std::isupper(static_cast<unsigned char>(code[k])) ||
                                 std::isdigit(static_cast<unsigned char>(code[k])) ||
                                 code[k] == '_'))
        ++k;
      if (k == code.size() || std::isspace(static_cast<unsigned char>(code[k]))) return;
      fail(formatText("unknown command '%s'", code.substr(0, std::min<size_t>(k + 1, 40)).c_str()));
    }
    std::vector<Word> words;
    while (at < code.size()) {
      while (at < code.size() && std::isspace(static_cast<unsigned char>(code[at]))) ++at;
      if (at >= code.size()) break;
      if (!letterAt(at))
        fail(formatText("unexpected character '%s' in '%s'", printable(code[at]).c_str(),
                 code.c_str()));
      const char letter = static_cast<char>(std::toupper(static_cast<unsigned char>(code[at])));
      ++at;
      while (at < code.size() && code[at] == ' ') ++at;  // "G1 X 10" is accepted
      const auto v = parseNumber(code, &at);
      if (!v) fail(formatText("word '%c' has no number in '%s'", letter, code.c_str()));
      if (!std::isfinite(*v)) fail(formatText("word '%c' is not finite in '%s'", letter, code.c_str()));
      words.push_back({letter, *v});
      // M and T commands take free text or parameters we do not need (M117 Printing...).
      if (words.size() == 1 && (letter == 'M' || letter == 'T')) break;
      if (words.size() == 2 && words[0].letter == 'N' && (letter == 'M' || letter == 'T')) break;
    }
    if (!words.empty() && words[0].letter == 'N') words.erase(words.begin());  // line number
    if (words.empty()) return;
    const Word cmd = words[0];
    words.erase(words.begin());
    if (cmd.letter == 'M') {
      if (cmd.value == 82) abs_e_ = true;
      if (cmd.value == 83) abs_e_ = false;
      return;
    }
    if (cmd.letter == 'T') return;
    if (cmd.letter != 'G')
      fail(formatText("'%c%g' is not a command (G, M or T expected; modal moves without G are not "
               "supported)",
               cmd.letter, cmd.value));
    std::array<std::optional<double>, 26> p;
    for (const Word& w : words) {
      auto& slot = p[size_t(w.letter - 'A')];
      if (slot) fail(formatText("word '%c' repeated in '%s'", w.letter, code.c_str()));
      slot = w.value;
    }
    auto arg = [&](char c) -> const std::optional<double>& { return p[size_t(c - 'A')]; };
    const double g = cmd.value;
    if (g == 0 || g == 1) {
      ++stats_.moves;
      Eigen::Vector3d to = pos_;
      for (int k = 0; k < 3; ++k)
        if (const auto& v = arg("XYZ"[k])) to[k] = abs_xyz_ ? *v * unit_ : pos_[k] + *v * unit_;
      double e = e_;
      if (const auto& v = arg('E')) e = abs_e_ ? *v * unit_ : e_ + *v * unit_;
      move(pos_, to, e - e_);
      pos_ = to;
      e_ = e;
    } else if (g == 2 || g == 3) {
      arc(g == 2, arg('X'), arg('Y'), arg('Z'), arg('E'), arg('I'), arg('J'), arg('R'));
    } else if (g == 17 || g == 18 || g == 19) {
      plane_ = static_cast<int>(g);
    } else if (g == 20) {
      unit_ = 25.4;
    } else if (g == 21) {
      unit_ = 1.0;
    } else if (g == 90 || g == 91) {
      abs_xyz_ = abs_e_ = (g == 90);
    } else if (g == 92) {
      const bool none = !arg('X') && !arg('Y') && !arg('Z') && !arg('E');
      for (int k = 0; k < 3; ++k) {
        if (const auto& v = arg("XYZ"[k])) pos_[k] = *v * unit_;
        else if (none) pos_[k] = 0.0;
      }
      if (const auto& v = arg('E')) e_ = *v * unit_;
      else if (none) e_ = 0.0;
    } else if (g == 28) {
      const bool none = !arg('X') && !arg('Y') && !arg('Z');
      for (int k = 0; k < 3; ++k)
        if (none || arg("XYZ"[k])) pos_[k] = 0.0;
    }
    // Other G commands (G4 dwell, G10/G11 firmware retraction, G29 probing, ...) move no
    // filament into the object.
  }

  void arc(bool cw, const std::optional<double>& x, const std::optional<double>& y,
           const std::optional<double>& z, const std::optional<double>& ev,
           const std::optional<double>& i, const std::optional<double>& j,
           const std::optional<double>& r) {
    ++stats_.moves;
    ++stats_.arcs;
    if (plane_ != 17) fail("arcs are supported in the XY plane only (G17)");
    Eigen::Vector3d to = pos_;
    if (x) to.x() = abs_xyz_ ? *x * unit_ : pos_.x() + *x * unit_;
    if (y) to.y() = abs_xyz_ ? *y * unit_ : pos_.y() + *y * unit_;
    if (z) to.z() = abs_xyz_ ? *z * unit_ : pos_.z() + *z * unit_;
    double e = e_;
    if (ev) e = abs_e_ ? *ev * unit_ : e_ + *ev * unit_;
    const Eigen::Vector2d s = pos_.head<2>(), t = to.head<2>();
    Eigen::Vector2d c;
    if (i || j) {
      if (r) fail("arc with both I/J and R");
      c = s + Eigen::Vector2d(i ? *i * unit_ : 0.0, j ? *j * unit_ : 0.0);
    } else if (r) {
      const double rad = *r * unit_;
      const Eigen::Vector2d d = t - s;
      const double L = d.norm();
      if (!(L > 0.0)) fail("arc with R needs distinct start and end points");
      if (std::abs(rad) < L / 2.0 * (1.0 - 1e-9))
        fail("arc radius R is smaller than half the chord");
      const double hdist = std::sqrt(std::max(0.0, rad * rad - L * L / 4.0));
      const Eigen::Vector2d n(-d.y() / L, d.x() / L);  // left of s->t
      // Centre right of the chord for a short clockwise arc, left for a short CCW one;
      // a negative R asks for the long arc (the other side).
      const double side = (cw ? -1.0 : 1.0) * (rad < 0 ? -1.0 : 1.0);
      c = (s + t) / 2.0 + side * hdist * n;
    } else {
      fail("arc without centre (I, J) or radius (R)");
    }
    const double r0 = (s - c).norm(), r1 = (t - c).norm();
    if (!(r0 > 0.0)) fail("arc of zero radius");
    const double a0 = std::atan2(s.y() - c.y(), s.x() - c.x());
    double a1 = std::atan2(t.y() - c.y(), t.x() - c.x());
    double sweep = a1 - a0;
    if (cw) {
      while (sweep >= 0.0) sweep -= 2 * kPi;
    } else {
      while (sweep <= 0.0) sweep += 2 * kPi;
    }
    // Same start and end point: a full circle. Otherwise, an arc within rounding of a full
    // turn is the short way (the ±2 pi of atan2 wrapping).
    if ((t - s).norm() > 1e-9 && std::abs(std::abs(sweep) - 2 * kPi) < 1e-9) sweep = 0.0;
    const int n = std::max(1, int(std::ceil(std::abs(sweep) / (opt_.arc_chord_deg * kPi / 180))));
    if (n > 1000000) fail("arc too finely divided");
    Eigen::Vector3d prev = pos_;
    const double de = e - e_;
    for (int k = 1; k <= n; ++k) {
      const double f = double(k) / n;
      Eigen::Vector3d q;
      if (k == n) {
        q = to;
      } else {
        const double a = a0 + sweep * f, rr = r0 + (r1 - r0) * f;
        q = Eigen::Vector3d(c.x() + rr * std::cos(a), c.y() + rr * std::sin(a),
                            pos_.z() + (to.z() - pos_.z()) * f);
      }
      move(prev, q, de / n);
      prev = q;
    }
    pos_ = to;
    e_ = e;
  }

  void move(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double de) {
    if (de < 0.0) {
      ++stats_.retractions;
      stats_.retracted_filament_mm += -de;
      return;
    }
    const bool xy = (to.head<2>() - from.head<2>()).squaredNorm() > 0.0;
    if (!(de > 0.0) || !xy) return;  // travel, or E without XY motion (unretract, prime)
    if (!counting()) {
      ++stats_.excluded_extrusions;
      stats_.excluded_filament_mm += de;
      levels_.insert(quantize(to.z()));
      return;
    }
    const double z = to.z();
    double h = height_;
    if (!(h > 0.0)) {
      // Distance to the next lower extrusion height (the bed for the first one).
      auto it = levels_.lower_bound(quantize(z) - 1);
      h = z - (it == levels_.begin() ? 0.0 : double(*std::prev(it)) * kLayerTol);
    }
    h = std::clamp(h, 0.0, std::max(0.0, z));
    levels_.insert(quantize(z));
    GcodeSegment s;
    const Eigen::Vector3d down(0.0, 0.0, opt_.bead_at_nozzle ? 0.0 : h / 2.0);
    s.a = from - down;
    s.b = to - down;
    s.filament_mm = de;
    s.width_mm = width_ > 0.0                  ? width_
                 : opt_.default_width_mm > 0.0 ? opt_.default_width_mm
                 : flavour_ == GcodeFlavour::kCura ? 0.4
                                                   : 0.45;
    s.nozzle_z_mm = z;
    s.line = line_;
    segments_.push_back(s);
    counted_levels_.insert(quantize(z));
  }

  static long long quantize(double z) { return std::llround(z / kLayerTol); }
  static std::string printable(char c) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7F) return std::string(1, c);
    return formatText("\\x%02X", u);
  }

  const GcodeOptions& opt_;
  std::string source_;
  GcodeFlavour flavour_;
  std::string line_comment_;  // the current line's ';' comment (Slic3r's per-move labels)
  bool label_open_ = false;   // inside a ;TYPE: label (closed by Cura's ;TIME_ELAPSED:)
  int templates_ = 0;         // unresolved templates skipped
  std::vector<std::string> warnings_;
  std::set<std::string> excluded_;
  int line_ = 0;
  // Machine state.
  Eigen::Vector3d pos_ = Eigen::Vector3d::Zero();
  double e_ = 0.0;
  bool abs_xyz_ = true, abs_e_ = true;
  double unit_ = 1.0;
  int plane_ = 17;
  // Slicer tags.
  std::string type_;
  bool type_excluded_ = false, in_wipe_ = false;
  double height_ = 0.0, width_ = 0.0, file_diameter_ = 0.0;
  // Output.
  std::set<long long> levels_, counted_levels_;  // extrusion heights, units of kLayerTol
  std::vector<GcodeSegment> segments_;
  GcodeStats stats_;
};

// Convex hull of discs of radius r_i around points p_i (the disc as a circumscribing
// kDiscPoints-gon): per radius, the hull of the points widened at its vertices.
std::vector<Eigen::Vector2d> widenedHull(const std::vector<Eigen::Vector2d>& points,
                                         const std::vector<double>& radii) {
  std::map<double, std::vector<Eigen::Vector2d>> by_radius;
  for (size_t i = 0; i < points.size(); ++i) by_radius[radii[i]].push_back(points[i]);
  std::vector<Eigen::Vector2d> pts;
  const double grow = 1.0 / std::cos(kPi / kDiscPoints);
  for (auto& [radius, group] : by_radius) {
    const double r = radius * grow;
    for (const auto& q : convexHull(std::move(group))) {
      for (int k = 0; k < kDiscPoints; ++k) {
        const double a = 2 * kPi * (k + 0.5) / kDiscPoints;
        pts.emplace_back(q.x() + r * std::cos(a), q.y() + r * std::sin(a));
      }
    }
  }
  return convexHull(std::move(pts));
}

GcodeResult Parser::finish() {
  GcodeResult R;
  R.options = opt_;
  R.stats = stats_;
  R.slicer = detail::flavourSlicerName(flavour_);
  R.object_rule = detail::flavourRule(flavour_);
  if (flavour_ == GcodeFlavour::kUnlabelled || flavour_ == GcodeFlavour::kSlic3rUnlabelled ||
      flavour_ == GcodeFlavour::kLabelled)
    R.warnings.push_back(R.object_rule);
  R.warnings.insert(R.warnings.end(), warnings_.begin(), warnings_.end());
  if (templates_ > 10)
    R.warnings.push_back(formatText("%d more unresolved templates skipped outside the object",
                                    templates_ - 10));
  R.stats.extrusions = segments_.size();
  R.stats.layers = counted_levels_.size();
  if (segments_.empty())
    throwError(ErrorCode::kBadInput,
               formatText("G-code '%s' has no extrusion that counts as the object (%zu extruding "
                   "moves left out: %s)",
                   source_.c_str(), stats_.excluded_extrusions, R.object_rule.c_str()));
  R.filament_diameter_mm = opt_.filament_diameter_mm > 0.0 ? opt_.filament_diameter_mm
                           : file_diameter_ > 0.0           ? file_diameter_
                                                            : 1.75;
  if (!(opt_.filament_diameter_mm > 0.0) && !(file_diameter_ > 0.0))
    R.warnings.push_back("the file does not state the filament diameter: 1.75 mm assumed for the "
                         "volume (GcodeOptions::filament_diameter_mm)");
  const double area = kPi * R.filament_diameter_mm * R.filament_diameter_mm / 4.0;
  // Moments about a point near the object (the first segment's start) for precision.
  const Eigen::Vector3d ref = segments_.front().a;
  Moments local;
  R.lo = R.hi = segments_.front().a;
  for (const auto& s : segments_) {
    R.filament_mm += s.filament_mm;
    local += segmentMoments(s.a - ref, s.b - ref, s.filament_mm * area);
    R.lo = R.lo.cwiseMin(s.a).cwiseMin(s.b);
    R.hi = R.hi.cwiseMax(s.a).cwiseMax(s.b);
  }
  R.volume_mm3 = R.filament_mm * area;
  R.centre_of_mass = local.centreOfMass() + ref;
  R.inertia = local.inertia();
  // The same moments about the origin of the G-code frame.
  R.moments.v = local.v;
  R.moments.p = local.p + local.v * ref;
  R.moments.pp = local.pp + local.p * ref.transpose() + ref * local.p.transpose() +
                 local.v * ref * ref.transpose();
  const Principal pr = principal(R.inertia);
  R.principal_moments = pr.moments;
  R.principal_axes = pr.axes;

  // First layer and footprint.
  double zmin = segments_.front().nozzle_z_mm;
  for (const auto& s : segments_) zmin = std::min(zmin, s.nozzle_z_mm);
  R.first_layer_nozzle_z_mm = zmin;
  std::vector<Eigen::Vector2d> ends;
  std::vector<double> radii;
  Eigen::Vector2d mean(0, 0);
  for (const auto& s : segments_) {
    if (s.nozzle_z_mm > zmin + kLayerTol) continue;
    ++R.first_layer_segments;
    for (const Eigen::Vector3d* p : {&s.a, &s.b}) {
      ends.push_back(p->head<2>());
      radii.push_back(s.width_mm / 2.0);
      mean += p->head<2>();
    }
  }
  mean /= double(ends.size());
  R.footprint = widenedHull(ends, radii);
  R.footprint_centroid = polygonCentroid(R.footprint, &R.footprint_area_mm2);
  R.footprint_area_mm2 = std::abs(R.footprint_area_mm2);

  const Eigen::Vector2d com_xy = R.centre_of_mass.head<2>();
  if (opt_.stand) {
    R.has_stand = true;
    R.margin_mm = signedMargin(R.footprint, com_xy);
    R.stands = R.margin_mm > 0.0;
    if (!R.stands) {
      R.failures.push_back(
          formatText("centre of mass (%.3f, %.3f) is outside the first-layer footprint (margin %.3f mm)",
              com_xy.x(), com_xy.y(), R.margin_mm));
    } else if (!(R.margin_mm > opt_.min_margin_mm)) {
      R.failures.push_back(formatText("support margin %.3f mm is not above the minimum %.3f mm",
                               R.margin_mm, opt_.min_margin_mm));
    }
  }
  if (opt_.spin) {
    R.has_spin = true;
    R.pointed = !(R.footprint_area_mm2 > 1e-9);
    const int a = opt_.spin_axis, b = (a + 1) % 3, c = (a + 2) % 3;
    R.spin_axis = a;
    if (opt_.spin_point) {
      R.axis_point = *opt_.spin_point;
    } else if (a != 2) {
      R.axis_point = 0.5 * (R.lo + R.hi);  // the bounding-box centre
    } else {
      const Eigen::Vector2d xy = R.pointed ? mean : R.footprint_centroid;
      R.axis_point = Eigen::Vector3d(xy.x(), xy.y(), zmin);
    }
    R.spin_point = R.axis_point.head<2>();
    const Eigen::Matrix3d& I = R.inertia;
    R.axis_angle_deg =
        std::acos(std::min(1.0, std::abs(R.principal_axes.col(2)[a]))) * 180.0 / kPi;
    Eigen::Vector3d off = R.centre_of_mass - R.axis_point;
    off[a] = 0.0;
    R.com_offset_mm = off.norm();
    const double i33 = I(a, a);
    if (i33 > 0.0) {
      R.e_spin = (I(b, b) * I(b, b) + I(c, c) * I(c, c) + 2.0 * I(b, c) * I(b, c)) / (i33 * i33);
      R.e_axis = (I(b, a) * I(b, a) + I(c, a) * I(c, a)) / (i33 * i33);
    }
    const char* axis_name = a == 0 ? "x" : a == 1 ? "y" : "z";
    if (opt_.max_spin_energy > 0.0 && !(R.e_spin <= opt_.max_spin_energy))
      R.failures.push_back(formatText("spin energy %.4f exceeds %.4f", R.e_spin, opt_.max_spin_energy));
    if (opt_.max_axis_angle_deg > 0.0 && !(R.axis_angle_deg <= opt_.max_axis_angle_deg))
      R.failures.push_back(formatText("largest principal axis is %.3f deg from %s (limit %.3f)",
                               R.axis_angle_deg, axis_name, opt_.max_axis_angle_deg));
    if (opt_.max_com_offset_mm > 0.0 && !(R.com_offset_mm <= opt_.max_com_offset_mm))
      R.failures.push_back(formatText("centre of mass is %.4f mm from the spin axis (limit %.4f)",
                                      R.com_offset_mm, opt_.max_com_offset_mm));
  }
  R.segments = std::move(segments_);
  return R;
}

}  // namespace

GcodeResult analyzeGcode(const std::string& text, const GcodeOptions& options,
                         const std::string& source, const RunContext& run) {
  std::string err;
  if (!options.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  Parser parser(options, source, detail::detectGcodeFlavour(text));
  size_t at = 0;
  int number = 0;
  while (at < text.size()) {
    size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    ++number;
    if (number % 4096 == 0) run.throwIfCancelled();
    parser.line(text.substr(at, end - at), number);
    at = end + 1;
  }
  GcodeResult r = parser.finish();
  r.stats.lines = size_t(number);
  return r;
}

}  // namespace sfcarve
