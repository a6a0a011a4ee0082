// Mass properties of what a printer lays down, measured from the G-code a slicer wrote.
//
// The G-code is read into extrusion segments; the filament pushed into the nozzle along each
// segment is its mass, spread uniformly along it (a uniform line mass: closed-form centroid
// and second moments). From the segments: total filament, centre of mass, inertia, the
// first-layer footprint (support polygon), the standing margin and the spin figures, with
// the same definitions as verify.h uses for a mesh.
//
// Spaces: the G-code's own frame, millimetres (the slicer's bed coordinates: PrusaSlicer
// centres the object on the bed, z = 0 is the bed). gcode_compare.h puts results into the
// frame of a mesh or a carve report.
//
// What is read (one command per line; ';' and '(...)' comments; N line numbers and '*'
// checksums are skipped; words may be unspaced, "G1X1E2"; numbers are plain decimals):
//   G0/G1 moves; G2/G3 arcs in the XY plane (I J centre offset or R radius, helical Z and
//   linear E along the arc; split into chords of at most options.arc_chord_deg);
//   G17 (G18/G19 arcs are refused); G20/G21 inch/mm; G90/G91 absolute/relative X Y Z and E
//   (as Marlin: G90/G91 set E too), M82/M83 absolute/relative E; G92 [X Y Z E] sets the
//   position (no axis: all to 0); G28 homes (named axes, or all, to 0). Every other command
//   (M104, T0, G4, G10/G11 firmware retraction, ...) and firmware macros (upper-case names
//   such as PRINT_START or EXCLUDE_OBJECT_START NAME=a) move nothing and are skipped. M200
//   (volumetric E) is not interpreted: E is taken as filament length.
// What is mass: a move with XY motion whose E increases. E moves without XY motion
// (retraction, unretraction, priming) and moves with decreasing E (retraction while
// wiping) contribute no mass.
// What is the object (detail/gcode_labels.h; docs/verify.md): the slicer is recognised from
// the header and its feature labels decide. PrusaSlicer, Cura and any file with ";TYPE:"
// labels: extrusions under a label not in options.excluded_types (skirt, brim, wipe tower,
// prime tower, custom start/end G-code, support), nothing before the first label (purge
// lines) and, for Cura, nothing after a layer's ";TIME_ELAPSED:" until the next label (the
// end G-code); moves between ";WIPE_START" and ";WIPE_END" are left out. Slic3r with
// --gcode-comments: each move's own comment. A file without labels counts every extrusion,
// and the result's warnings say so (GcodeResult::object_rule names the rule applied).
// Templates the slicer left unresolved ("G1 X0 Y{machine_depth}", "M104 S[temp]"): an error
// inside the object's moves; outside them (start / end G-code) the line is skipped with a
// warning.
// Where the mass sits (documented choice): at the centre of the bead, half a layer height
// below the nozzle. The layer height is the last ";HEIGHT:" comment (PrusaSlicer writes one
// per layer and per change); without them it is the distance from the nozzle z down to the
// previous (lower) z at which extrusion happened, the first layer resting on z = 0.
// options.bead_at_nozzle = true puts the mass at the nozzle z instead.
#pragma once
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sfcarve/core/moments.h"
#include "sfcarve/core/run_context.h"

namespace sfcarve {

struct GcodeOptions {
  // ;TYPE: names whose extrusions are not part of the object (compared case-insensitively).
  std::vector<std::string> excluded_types = {
      "Skirt/Brim", "Skirt",   "Brim",    "Wipe tower",         "Custom", "Support material",
      "Support material interface", "SUPPORT", "SUPPORT-INTERFACE", "SUPPORT-INFILL",
      "SUPPORT-ROOF", "SUPPORT-BOTTOM", "PRIME-TOWER", "Prime tower"};
  bool exclude_wipe = true;       // leave out moves between ;WIPE_START and ;WIPE_END
  bool bead_at_nozzle = false;    // mass at the nozzle z instead of half a layer below it
  // Filament diameter, mm; 0 = the file's "; filament_diameter = D" comment, else 1.75 (Cura
  // writes none: a warning says that 1.75 was assumed).
  double filament_diameter_mm = 0.0;
  // Width of an extrusion for the footprint where the file has no ";WIDTH:" comment, mm; 0 =
  // the slicer's default line width (Cura: 0.4, its line_width for a 0.4 mm nozzle; else
  // 0.45, PrusaSlicer's).
  double default_width_mm = 0.0;
  double arc_chord_deg = 5.0;     // arcs are split into chords of at most this angle, [0.01, 90]
  bool stand = false;             // check the centre of mass against the footprint
  double min_margin_mm = 0.0;     // with stand: fail unless the margin exceeds this, mm
  bool spin = false;              // report the spin figures
  double max_spin_energy = 0.0;     // with spin: fail when E_spin exceeds this (<= 0: off)
  // With spin: fail when the largest principal axis is farther from the spin axis, degrees, in
  // [0, 90] (<= 0: off).
  double max_axis_angle_deg = 0.0;
  double max_com_offset_mm = 0.0;   // with spin: fail when the com is farther from the spin axis
                                    // (<= 0: off)
  // The spin axis (as verify.h): world axis 0 = x, 1 = y (a yo-yo) or 2 = z (a top, default),
  // through spin_point (G-code frame, mm) when given, else: axis z: the footprint centroid (the
  // mean of the first layer's endpoints when the footprint has no area, a pointed bottom);
  // axis x or y: the centre of the bounding box of the counted segments.
  int spin_axis = 2;
  std::optional<Eigen::Vector3d> spin_point;
  bool IsValid(std::string* error) const;
};

// One extrusion that counts as mass. Endpoints are where the mass sits (see bead z above).
struct GcodeSegment {
  Eigen::Vector3d a{0, 0, 0}, b{0, 0, 0};  // G-code frame, mm
  double filament_mm = 0.0;                // E advanced along the segment (> 0)
  double width_mm = 0.0;                   // extrusion width (;WIDTH: or the default)
  double nozzle_z_mm = 0.0;                // nozzle z at the segment's end
  int line = 0;                            // 1-based line of the G-code file
};

struct GcodeStats {
  size_t lines = 0;              // lines read
  size_t moves = 0;              // G0-G3 commands
  size_t extrusions = 0;         // segments counted as mass (arc chords counted one by one)
  size_t excluded_extrusions = 0;  // extruding moves left out (outside the object's labels)
  size_t retractions = 0;        // E decreases (with or without XY motion)
  size_t arcs = 0;               // G2/G3 commands
  double excluded_filament_mm = 0.0;   // filament of the left-out extrusions
  double retracted_filament_mm = 0.0;  // sum of E decreases
  size_t layers = 0;             // distinct nozzle heights of counted extrusions
};

struct GcodeResult {
  GcodeOptions options;
  GcodeStats stats;
  std::string slicer;       // recognised from the header: prusaslicer, cura, slic3r, unknown
  std::string object_rule;  // which extrusions counted as the object (one sentence)
  // Fallbacks and assumptions the figures depend on: no feature labels, filament diameter
  // assumed, unresolved templates skipped outside the object (at most 10, then a count).
  std::vector<std::string> warnings;
  std::vector<GcodeSegment> segments;  // counted extrusions in file order
  double filament_mm = 0.0;            // total filament of the counted extrusions, mm
  double filament_diameter_mm = 1.75;  // used for the volume
  double volume_mm3 = 0.0;             // filament_mm * pi d^2 / 4
  // Mass moments with the filament volume as mass (mm^3, mm^4, mm^5): comparable with
  // meshMoments of the model (body.h). About the G-code frame's origin.
  Moments moments;
  Eigen::Vector3d centre_of_mass{0, 0, 0};            // mm
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the centre of mass, mm^5
  Eigen::Vector3d principal_moments{0, 0, 0};         // ascending
  Eigen::Matrix3d principal_axes = Eigen::Matrix3d::Identity();  // columns
  Eigen::Vector3d lo{0, 0, 0}, hi{0, 0, 0};  // bounding box of the counted segments, mm

  // The first layer: the counted extrusions at the lowest nozzle z. Its footprint is the
  // convex hull of those segments each widened by half its extrusion width (Minkowski sum
  // of the endpoint hull with a disc, the disc as a 32-gon circumscribing the circle),
  // i.e. the outline of the extruded beads, CCW. PrusaSlicer places the outer edge of the
  // external perimeter on the model's cross-section, so this is the hull of the model's
  // section at the first layer's mid-height.
  double first_layer_nozzle_z_mm = 0.0;
  size_t first_layer_segments = 0;
  std::vector<Eigen::Vector2d> footprint;
  double footprint_area_mm2 = 0.0;
  Eigen::Vector2d footprint_centroid{0, 0};  // area centroid of the hull

  bool has_stand = false, has_spin = false;
  double margin_mm = 0.0;  // signed distance of the com's xy to the footprint, > 0 inside
  bool stands = false;
  // Spin (verify.h definitions) about the spin axis a = options.spin_axis through axis_point
  // (see GcodeOptions); indices (1, 2, 3) below are (b, c, a) with (b, c) = (a+1, a+2) mod 3.
  int spin_axis = 2;
  Eigen::Vector3d axis_point{0, 0, 0};  // a point of the spin axis, mm
  Eigen::Vector2d spin_point{0, 0};     // its xy (the vertical spin axis for a = z)
  bool pointed = false;
  double axis_angle_deg = 0.0;  // largest principal axis from the spin axis, [0, 90]
  double com_offset_mm = 0.0;   // distance of the com from the spin axis
  double e_spin = 0.0;          // (I11^2 + I22^2 + 2 I12^2) / I33^2
  double e_axis = 0.0;          // (I13^2 + I23^2) / I33^2

  std::vector<std::string> failures;  // failed checks; empty when passed
  bool passed() const { return failures.empty(); }
  nlohmann::json toJson() const;  // deterministic; no segments
  std::string summary() const;    // several lines
};

// Analyses G-code text. `source` names it in error messages. Throws Error(kBadOptions) for
// invalid options and Error(kBadInput) "SOURCE:LINE: ..." for malformed G-code (a word
// without a number, a number that does not parse or is not finite, a character that starts
// no word, an arc without centre or radius, an arc outside the XY plane, a template the slicer
// left unresolved inside the object's moves), and for G-code with no counted extrusion. `run` is polled for a cancel every 4096 lines.
GcodeResult analyzeGcode(const std::string& text, const GcodeOptions& options = {},
                         const std::string& source = "gcode",
                         const RunContext& run = RunContext());

// Reads the file and analyses it. Error(kBadInput) when it is missing, empty, or binary
// G-code (PrusaSlicer's .bgcode).
GcodeResult analyzeGcodeFile(const std::string& path, const GcodeOptions& options = {},
                             const RunContext& run = RunContext());

// Moments of a uniform line mass of total mass m from a to b: v = m, p = m (a + b) / 2,
// pp = m ((a a^T + b b^T) / 3 + (a b^T + b a^T) / 6).
Moments segmentMoments(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double m);

}  // namespace sfcarve
