// G-code reader and mass properties, on small hand-written G-code with known answers.
#include "sfcarve/check/gcode.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "sfcarve/geometry/body.h"
#include "sfcarve/core/error.h"
#include "sfcarve/check/gcode_compare.h"
#include "sfcarve/io/mesh_io.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Options with a filament of cross-section 1 mm^2, so volumes equal filament lengths.
GcodeOptions unitArea() {
  GcodeOptions o;
  o.filament_diameter_mm = 2.0 / std::sqrt(kPi);
  return o;
}

GcodeResult run(const std::string& g, GcodeOptions o = unitArea()) {
  return analyzeGcode(g, o, "test.gcode");
}

void expectBad(const std::string& g, const std::string& want_in_message) {
  try {
    run(g);
    ADD_FAILURE() << "no error for: " << g;
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kBadInput) << g;
    EXPECT_NE(std::string(e.what()).find(want_in_message), std::string::npos)
        << "message '" << e.what() << "' lacks '" << want_in_message << "'";
  }
}

TEST(Gcode, AbsoluteExtrusion) {
  const GcodeResult r = run(
      "G21\nG90\nM82\nG92 E0\n"
      "G1 Z0.2 F3000\n"
      "G1 X0 Y0\n"
      "G1 X10 Y0 E1.5\n");
  ASSERT_EQ(r.segments.size(), 1u);
  EXPECT_DOUBLE_EQ(r.filament_mm, 1.5);
  EXPECT_NEAR(r.volume_mm3, 1.5, 1e-12);
  // First layer: bead centre half the layer (0.2 above the bed) below the nozzle.
  EXPECT_NEAR(r.centre_of_mass.x(), 5.0, 1e-12);
  EXPECT_NEAR(r.centre_of_mass.y(), 0.0, 1e-12);
  EXPECT_NEAR(r.centre_of_mass.z(), 0.1, 1e-12);
  EXPECT_EQ(r.segments[0].line, 7);
  EXPECT_EQ(r.stats.lines, 7u);

  GcodeOptions at_nozzle = unitArea();
  at_nozzle.bead_at_nozzle = true;
  EXPECT_NEAR(run("G1 Z0.2\nG1 X10 E1\n", at_nozzle).centre_of_mass.z(), 0.2, 1e-12);
}

TEST(Gcode, RelativeExtrusion) {
  // M83: E is relative; 1 mm of filament along the first side, 2 along the second.
  const GcodeResult r = run("M83\nG1 Z0.2\nG1 X10 E1\nG1 Y10 E2\n");
  ASSERT_EQ(r.segments.size(), 2u);
  EXPECT_DOUBLE_EQ(r.filament_mm, 3.0);
  EXPECT_NEAR(r.centre_of_mass.x(), (1 * 5.0 + 2 * 10.0) / 3.0, 1e-12);
  EXPECT_NEAR(r.centre_of_mass.y(), (1 * 0.0 + 2 * 5.0) / 3.0, 1e-12);
  // G91 makes E relative too (as Marlin), M82 after it makes E absolute again.
  const GcodeResult g91 = run("G1 Z0.2\nG91\nG1 X10 E1\nG1 X10 E1\nM82\nG1 X10 E3\n");
  EXPECT_DOUBLE_EQ(g91.filament_mm, 3.0);  // 1 + 1 + (3 - 2)
  EXPECT_NEAR(g91.segments.back().b.x(), 30.0, 1e-12);
}

TEST(Gcode, G92ResetsExtruderAndPosition) {
  const GcodeResult r = run("G1 Z0.2\nG1 X10 E5\nG92 E0\nG1 X20 E2\nG92 X0 Y0\nG1 X5 E3\n");
  EXPECT_DOUBLE_EQ(r.filament_mm, 8.0);  // 5 + 2 + 1
  ASSERT_EQ(r.segments.size(), 3u);
  EXPECT_NEAR(r.segments[2].a.x(), 0.0, 1e-12);  // G92 X0 set the position
  EXPECT_NEAR(r.segments[2].b.x(), 5.0, 1e-12);
  // G92 without axes: everything to 0.
  const GcodeResult all = run("G1 Z0.2\nG1 X10 E5\nG92\nG1 X3 Z0.2 E1\n");
  EXPECT_DOUBLE_EQ(all.filament_mm, 6.0);
}

TEST(Gcode, RetractionsCarryNoMass) {
  const GcodeResult r = run(
      "G1 Z0.2\n"
      "G1 X10 E5\n"          // 5
      "G1 E3\n"              // retract 2, no XY
      "G1 X20 Y5\n"          // travel
      "G1 E5\n"              // unretract: no XY, no mass
      "G1 X30 E6\n"          // 1
      "G1 X31 E5.5\n"        // retraction while moving (wipe): no mass
      "G1 X32 E5.5\n");      // travel
  EXPECT_DOUBLE_EQ(r.filament_mm, 6.0);
  EXPECT_EQ(r.segments.size(), 2u);
  EXPECT_EQ(r.stats.retractions, 2u);
  EXPECT_NEAR(r.stats.retracted_filament_mm, 2.5, 1e-12);
  // A Z-only move with E (a prime at a new height) is no mass either.
  EXPECT_DOUBLE_EQ(run("G1 Z0.2\nG1 X1 E1\nG1 Z0.4 E2\n").filament_mm, 1.0);
}

TEST(Gcode, SkirtBrimWipeAndCustomLeftOut) {
  const std::string g =
      ";TYPE:Custom\n"
      "G1 Z0.2\nG1 X60 E9 ; purge line\n"
      "G92 E0\n"
      ";TYPE:Skirt/Brim\n"
      ";WIDTH:0.7\n"
      "G1 X-20 Y-20 E3\n"
      ";TYPE:External perimeter\n"
      ";WIDTH:0.45\n"
      "G1 X0 Y0\n"
      "G1 X10 Y0 E4\n"
      ";WIPE_START\n"
      "G1 X12 Y0 E4.5\n"
      ";WIPE_END\n"
      "G1 X10 Y10 E5.5\n";
  const GcodeResult r = run(g);
  EXPECT_DOUBLE_EQ(r.filament_mm, 2.0);  // 4 - 3 and 5.5 - 4.5
  EXPECT_EQ(r.segments.size(), 2u);
  EXPECT_EQ(r.stats.excluded_extrusions, 3u);  // purge, skirt, wipe
  EXPECT_NEAR(r.stats.excluded_filament_mm, 9.0 + 3.0 + 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(r.segments[0].width_mm, 0.45);
  // Nothing left out when asked.
  GcodeOptions keep = unitArea();
  keep.excluded_types.clear();
  keep.exclude_wipe = false;
  EXPECT_DOUBLE_EQ(run(g, keep).filament_mm, 14.5);
  // ;TYPE: names are compared case-insensitively (Cura writes ;TYPE:SKIRT).
  EXPECT_DOUBLE_EQ(run(";TYPE:SKIRT\nG1 Z0.2\nG1 X5 E5\n;TYPE:WALL-OUTER\nG1 X10 E6\n").filament_mm,
                   1.0);
  // Only left-out extrusion: an error, not an empty result.
  expectBad(";TYPE:Skirt/Brim\nG1 Z0.2\nG1 X5 E5\n", "no extrusion");
}

// Cura: the start G-code's purge line comes before the first ;TYPE: label, the skirt is
// labelled SKIRT, and the end G-code follows the last layer's ;TIME_ELAPSED:; only the walls and
// fill count. Cura leaves the printer's templates unresolved on the command line: outside the
// object a warning, inside it an error that says so.
const char* kCuraLike =
    ";FLAVOR:Marlin\n;Layer height: 0.2\n\n;Generated with Cura_SteamEngine 4.13.0\n"
    "M82 ;absolute extrusion mode\nG92 E0\nG1 Z0.3\nG1 X0.1 Y20\n"
    "G1 X0.1 Y200.0 Z0.3 F1500.0 E15 ; Draw the first line\nG92 E0\n"
    ";LAYER_COUNT:2\n;LAYER:0\nG0 X-5 Y-5 Z0.2\n;TYPE:SKIRT\nG1 X-5 Y15 E3\nG0 X0 Y0\n"
    ";TYPE:WALL-OUTER\n;MESH:box.stl\nG1 X10 Y0 E4\nG1 X10 Y10 E5\n;TYPE:FILL\n"
    "G1 X0 Y10 E6\nG1 X0 Y0 E7\n;TIME_ELAPSED:1.5\n;LAYER:1\n;TYPE:WALL-INNER\n"
    "G0 Z0.4\nG1 X10 Y0 E8\n;TIME_ELAPSED:3.0\nG91\nG1 X5 Y5 E2 ;Wipe out\nG90\n"
    "G1 X0 Y{machine_depth} ;Present print\nM84\n;End of Gcode\n";

TEST(Gcode, CuraCountsTheObjectsLabelsOnly) {
  const GcodeResult r = run(kCuraLike);
  EXPECT_EQ(r.slicer, "cura");
  EXPECT_DOUBLE_EQ(r.filament_mm, 5.0);  // 4 sides of layer 0 and one of layer 1
  EXPECT_EQ(r.stats.excluded_extrusions, 3u);  // purge line, skirt, end G-code
  EXPECT_NEAR(r.stats.excluded_filament_mm, 15.0 + 3.0 + 2.0, 1e-12);
  EXPECT_NEAR(r.footprint_area_mm2, 100.0 + 40.0 * 0.2 + kPi * 0.04, 0.05);  // Cura's 0.4 lines
  EXPECT_DOUBLE_EQ(r.segments.front().width_mm, 0.4);
  ASSERT_EQ(r.warnings.size(), 1u);  // the template; the diameter is given (unit area)
  GcodeOptions o;
  const GcodeResult d = analyzeGcode(kCuraLike, o, "cura.gcode");
  ASSERT_EQ(d.warnings.size(), 2u);
  EXPECT_NE(d.warnings[0].find("line 33: the slicer left the template '{machine_depth}' "
                               "unresolved"), std::string::npos) << d.warnings[0];
  EXPECT_NE(d.warnings[1].find("1.75 mm assumed"), std::string::npos) << d.warnings[1];
  EXPECT_DOUBLE_EQ(d.filament_diameter_mm, 1.75);
  // The same template inside the object's moves is an error naming it.
  std::string inside = kCuraLike;
  inside.insert(inside.find("G1 X10 Y10 E5"), "G1 X10 Y{machine_depth} E4.5\n");
  expectBad(inside, "left the template '{machine_depth}' unresolved");
}

// PrusaSlicer: nothing counts before the first label; unknown labels fall back to the ;TYPE:
// rule and say so; no labels at all: every extrusion counts, with a warning.
TEST(Gcode, FeatureLabelRulesPerSlicer) {
  const std::string prusa =
      "; generated by PrusaSlicer 2.5.0+linux-x64 on 2024-01-01 at 00:00:00 UTC\n"
      "G1 Z0.2\nG1 X60 E9\n;TYPE:External perimeter\nG1 X70 E10\n";
  GcodeResult r = run(prusa);
  EXPECT_EQ(r.slicer, "prusaslicer");
  EXPECT_DOUBLE_EQ(r.filament_mm, 1.0);
  EXPECT_TRUE(r.warnings.empty());
  r = run("G1 Z0.2\nG1 X60 E9\n;TYPE:Outer wall\nG1 X70 E10\n;TYPE:Prime tower\nG1 X80 E12\n");
  EXPECT_EQ(r.slicer, "unknown");
  EXPECT_DOUBLE_EQ(r.filament_mm, 1.0);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("fell back to the ;TYPE: rule"), std::string::npos);
  r = run("G1 Z0.2\nG1 X60 E9\nG1 X70 E10\n");
  EXPECT_DOUBLE_EQ(r.filament_mm, 10.0);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("fell back to counting every extrusion"), std::string::npos);
  // Without labels no line is known to be outside the object: a template is an error.
  expectBad("G1 Z0.2\nG1 X60 E9\nM104 S[first_layer_temperature]\n", "left the template");
  // Slic3r: each move's own comment (--gcode-comments).
  const std::string slic3r =
      "; generated by Slic3r 1.3.0 on 2024-01-01 at 00:00:00\nG1 Z0.35\n"
      "G1 X10 E1 ; skirt\nG1 X20 E2 ; perimeter\nG1 X30 E3 ; infill\n"
      "G1 X40 E4 ; support material\nG1 X50 E5 ; infill (bridge)\nG1 X60 E6\n";
  r = run(slic3r);
  EXPECT_EQ(r.slicer, "slic3r");
  EXPECT_DOUBLE_EQ(r.filament_mm, 3.0);  // perimeter, infill, bridge infill
  EXPECT_TRUE(r.warnings.empty());
  r = run("; generated by Slic3r 1.3.0 on 2024-01-01 at 00:00:00\nG1 Z0.35\nG1 X10 E1\n"
          "G1 X20 E2\n");
  EXPECT_DOUBLE_EQ(r.filament_mm, 2.0);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("--gcode-comments"), std::string::npos);
}

// A 10 x 10 mm square of four sides, 1 mm of filament per side (unit cross-section) at
// nozzle z 0.2, extrusion width 0.4.
const char* kSquare =
    "G21\nG90\nM83\n"
    ";LAYER_CHANGE\n;Z:0.2\n;HEIGHT:0.2\n"
    "G1 Z0.2\nG1 X0 Y0\n"
    ";TYPE:External perimeter\n;WIDTH:0.4\n"
    "G1 X10 Y0 E1\nG1 X10 Y10 E1\nG1 X0 Y10 E1\nG1 X0 Y0 E1\n";

TEST(Gcode, SquareCentroidInertiaFootprint) {
  GcodeOptions o = unitArea();
  o.stand = true;
  o.spin = true;
  const GcodeResult r = run(kSquare, o);
  EXPECT_DOUBLE_EQ(r.filament_mm, 4.0);
  EXPECT_NEAR(r.volume_mm3, 4.0, 1e-12);
  EXPECT_NEAR((r.centre_of_mass - Eigen::Vector3d(5, 5, 0.1)).norm(), 0.0, 1e-12);
  // Line masses: a side of mass 1 and length 10 has m L^2 / 12 about its centre.
  // I_zz = 4 (100/12 + 25); I_xx = I_yy = 2 * 25 + 2 * 100/12; no products.
  const double izz = 4 * (100.0 / 12 + 25.0), ixx = 2 * 25.0 + 2 * 100.0 / 12;
  EXPECT_NEAR(r.inertia(2, 2), izz, 1e-9);
  EXPECT_NEAR(r.inertia(0, 0), ixx, 1e-9);
  EXPECT_NEAR(r.inertia(1, 1), ixx, 1e-9);
  EXPECT_NEAR(r.inertia(0, 1), 0.0, 1e-9);
  EXPECT_NEAR(r.inertia(0, 2), 0.0, 1e-9);
  EXPECT_NEAR(r.e_spin, 2 * ixx * ixx / (izz * izz), 1e-12);  // 0.5
  EXPECT_NEAR(r.e_spin, 0.5, 1e-12);
  EXPECT_NEAR(r.axis_angle_deg, 0.0, 1e-6);
  // Footprint: the square grown by half the width, corners rounded (a 32-gon
  // circumscribing the corner circles: its area exceeds pi r^2 by r^2 (32 tan(pi/32) - pi)).
  const double rr = 0.2;
  const double area = 10.4 * 10.4 - (4 - kPi) * rr * rr + rr * rr * (32 * std::tan(kPi / 32) - kPi);
  EXPECT_EQ(r.first_layer_segments, 4u);
  EXPECT_NEAR(r.footprint_area_mm2, area, 1e-9);
  EXPECT_NEAR((r.footprint_centroid - Eigen::Vector2d(5, 5)).norm(), 0.0, 1e-9);
  ASSERT_TRUE(r.has_stand);
  EXPECT_NEAR(r.margin_mm, 5.2, 1e-9);  // flat sides of the 32-gon lie at exactly r
  EXPECT_TRUE(r.stands);
  EXPECT_TRUE(r.passed());
  EXPECT_NEAR((r.spin_point - Eigen::Vector2d(5, 5)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(r.com_offset_mm, 0.0, 1e-9);
  // The same moments about the frame's origin: v, p = v c.
  EXPECT_NEAR((r.moments.p - 4.0 * r.centre_of_mass).norm(), 0.0, 1e-9);
}

TEST(Gcode, StandFailsOutsideAndBelowMinimumMargin) {
  // The square plus a heavy line on a second layer far to the right: com outside.
  const std::string g = std::string(kSquare) + "G1 Z0.4\nG1 X30 Y5\nG1 X40 Y5 E20\n";
  GcodeOptions o = unitArea();
  o.stand = true;
  const GcodeResult r = run(g, o);
  EXPECT_FALSE(r.stands);
  EXPECT_FALSE(r.passed());
  EXPECT_LT(r.margin_mm, 0.0);
  EXPECT_EQ(r.first_layer_segments, 4u);  // the second layer is not footprint
  o.min_margin_mm = 6.0;  // the square alone has 5.2
  const GcodeResult m = run(kSquare, o);
  EXPECT_TRUE(m.stands);
  EXPECT_FALSE(m.passed());
}

TEST(Gcode, LayerHeightsForBeadCentre) {
  // Without ;HEIGHT: the height is the step down to the previous extrusion level.
  const GcodeResult r = run("G1 Z0.3\nG1 X10 E1\nG1 Z0.5\nG1 X0 E2\n");
  ASSERT_EQ(r.segments.size(), 2u);
  EXPECT_NEAR(r.segments[0].a.z(), 0.15, 1e-12);
  EXPECT_NEAR(r.segments[1].a.z(), 0.4, 1e-12);
  EXPECT_EQ(r.stats.layers, 2u);
  // With ;HEIGHT: (a thick bridge 0.4 high at nozzle 0.9).
  const GcodeResult h = run("G1 Z0.5\nG1 X10 E1\n;HEIGHT:0.4\nG1 Z0.9\nG1 X0 E2\n");
  EXPECT_NEAR(h.segments[1].a.z(), 0.7, 1e-12);
}

TEST(Gcode, InchUnits) {
  const GcodeResult r = run("G20\nG1 Z0.01\nG1 X1 E0.1\n");
  EXPECT_NEAR(r.filament_mm, 2.54, 1e-12);
  EXPECT_NEAR(r.segments[0].b.x(), 25.4, 1e-12);
}

TEST(Gcode, Arcs) {
  GcodeOptions fine = unitArea();
  fine.arc_chord_deg = 0.5;
  // Quarter circle radius 10 about the origin, CCW from (10, 0) to (0, 10): the centroid of
  // a circular arc lies at r sin(a) / a from the centre along its bisector (a = half angle).
  const GcodeResult q = run("G1 Z0.2\nG1 X10 Y0\nG3 X0 Y10 I-10 J0 E2\n", fine);
  EXPECT_NEAR(q.filament_mm, 2.0, 1e-12);
  const double d = 10 * std::sin(kPi / 4) / (kPi / 4);
  EXPECT_NEAR(q.centre_of_mass.x(), d / std::sqrt(2.0), 1e-3);
  EXPECT_NEAR(q.centre_of_mass.y(), d / std::sqrt(2.0), 1e-3);
  EXPECT_EQ(q.stats.arcs, 1u);
  EXPECT_EQ(q.segments.size(), 180u);  // 90 degrees in 0.5 degree chords
  // The same quarter clockwise is the other three quarters.
  const GcodeResult cw = run("G1 Z0.2\nG1 X10 Y0\nG2 X0 Y10 I-10 J0 E2\n", fine);
  EXPECT_NEAR(cw.centre_of_mass.x(), -d / std::sqrt(2.0) / 3.0, 2e-3);
  // A full circle (same start and end): the centre.
  const GcodeResult full = run("G1 Z0.2\nG1 X10 Y0\nG2 X10 Y0 I-10 J0 E6\n", fine);
  EXPECT_NEAR(full.centre_of_mass.head<2>().norm(), 0.0, 1e-9);
  // R form: a clockwise half circle from (0, 0) to (10, 0) passes over the top.
  const GcodeResult half = run("G1 Z0.2\nG1 X0 Y0\nG2 X10 Y0 R5 E1\n", fine);
  EXPECT_NEAR(half.centre_of_mass.x(), 5.0, 1e-6);
  EXPECT_NEAR(half.centre_of_mass.y(), 2 * 5.0 / kPi, 1e-3);
}

TEST(Gcode, SegmentMomentsMatchIntegration) {
  const Eigen::Vector3d a(1, -2, 3), b(4, 5, -1);
  const Moments m = segmentMoments(a, b, 2.0);
  // Midpoint rule with many samples.
  Eigen::Matrix3d pp = Eigen::Matrix3d::Zero();
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d p = a + (b - a) * ((i + 0.5) / n);
    pp += 2.0 / n * p * p.transpose();
  }
  EXPECT_DOUBLE_EQ(m.v, 2.0);
  EXPECT_NEAR((m.p - (a + b)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((m.pp - pp).norm(), 0.0, 1e-6);
}

TEST(Gcode, SlicerCommentsAndCommandsSkipped) {
  const GcodeResult r = run(
      "; generated by hand\n"
      "M117 Printing... (50%) done\n"
      "EXCLUDE_OBJECT_START NAME=part_1\n"
      "PRINT_START BED=60\n"
      "T0\nM104 S200\nG4 P100\nG28\nG29\n"
      "N10 G1 Z0.2*45\n"
      "G1 X0 Y0 (a comment) F3000\n"
      "g1 x10 e1\r\n"           // lower case and CRLF
      "G1X20E2\n"               // unspaced words
      "%\n"
      "; filament_diameter = 2.85\n");
  EXPECT_DOUBLE_EQ(r.filament_mm, 2.0);
  EXPECT_DOUBLE_EQ(r.filament_diameter_mm, 2.0 / std::sqrt(kPi));  // the option wins
  GcodeOptions from_file;
  const GcodeResult f = run("G1 Z0.2\nG1 X10 E1\n; filament_diameter = 2.85,2.85\n", from_file);
  EXPECT_DOUBLE_EQ(f.filament_diameter_mm, 2.85);
  EXPECT_NEAR(f.volume_mm3, kPi * 2.85 * 2.85 / 4, 1e-12);
  EXPECT_DOUBLE_EQ(run("G1 Z0.2\nG1 X10 E1\n", from_file).filament_diameter_mm, 1.75);
}

TEST(Gcode, MalformedLinesAreErrorsWithLineNumbers) {
  expectBad("G1 Z0.2\nG1 X10 E1\nG1 Xabc\n", "test.gcode':3:");
  expectBad("G1 X\n", "word 'X' has no number");
  expectBad("G1 X1 X2 E1\n", "repeated");
  expectBad("G1 X1\n#define foo\n", ":2:");
  expectBad("G1 Xnan E1\n", "no number");
  expectBad("G1 X1e400 E1\n", "repeated");  // no exponents: X 1, E 400, then E again
  expectBad("G1 X1 E1\nhello world\n", "unknown command");
  expectBad("X10 Y10 E1\n", "not a command");
  expectBad(std::string("G1 X1\n\x01\x02\x03\n", 10), "\\x01");
  expectBad("G1 Z0.2\nG2 X10 Y0 E1\n", "arc without centre");
  expectBad("G1 Z0.2\nG18\nG2 X10 I5 E1\n", "XY plane");
  expectBad("G1 Z0.2\nG2 X10 Y0 R1 E1\n", "smaller than half the chord");
  expectBad("G1 Z0.2\nG1 X10\n", "no extrusion");
  expectBad("", "no extrusion");
  GcodeOptions bad;
  bad.default_width_mm = -1.0;
  EXPECT_THROW(analyzeGcode("G1 X1 E1\n", bad), Error);
}

TEST(Gcode, FileErrors) {
  const std::string dir = ::testing::TempDir();
  EXPECT_THROW(analyzeGcodeFile(dir + "/no_such.gcode"), Error);
  const std::string empty = dir + "/sfcarve_gcode_empty.gcode",
                    bin = dir + "/sfcarve_gcode_bin.bgcode";
  std::ofstream(empty).close();
  std::ofstream(bin) << "GCDE\x01\x00";
  EXPECT_THROW(analyzeGcodeFile(empty), Error);
  try {
    analyzeGcodeFile(bin);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("binary G-code"), std::string::npos);
  }
  std::remove(empty.c_str());
  std::remove(bin.c_str());
}

TEST(GcodeCompare, PlacementByFootprintCentroid) {
  // The square printed at (100, 100) on the bed; the model's contact polygon at the origin.
  const GcodeOptions o = unitArea();
  std::string shifted =
      "M83\nG1 Z0.2\nG1 X100 Y100\n;WIDTH:0.4\n"
      "G1 X110 Y100 E1\nG1 X110 Y110 E1\nG1 X100 Y110 E1\nG1 X100 Y100 E1\n";
  const GcodeResult s = run(shifted, o);
  FootprintFrame model;
  model.hull = {{-5, -5}, {5, -5}, {5, 5}, {-5, 5}};
  model.ground_z_mm = 2.0;
  const Eigen::Vector3d t = placementTranslation(s, model);
  EXPECT_NEAR((t - Eigen::Vector3d(-105, -105, 2.0)).norm(), 0.0, 1e-9);

  CarveReportFigures carve;
  carve.contact = model;
  carve.contact_area_mm2 = 100.0;
  carve.predicted_com = {0.5, 0.0, 2.1};
  carve.predicted_margin_mm = 4.5;
  carve.predicted_volume_mm3 = 4.0;
  const GcodeComparison c = compareWithCarve(s, carve);
  EXPECT_NEAR((c.printed_com - Eigen::Vector3d(0, 0, 2.1)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(c.com_distance_mm, 0.5, 1e-9);
  EXPECT_NEAR(c.printed_margin_mm, 5.2, 1e-9);
  EXPECT_NEAR(c.printed_margin_on_contact_mm, 5.0, 1e-9);
}

TEST(GcodeCompare, CarveReportKeys) {
  const nlohmann::json ok = nlohmann::json::parse(R"({
    "contact": {"ground_z_mm": 0.5, "area_mm2": 4.0,
                "support_polygon_mm": [[0, 0], [2, 0], [2, 2], [0, 2]]},
    "predicted": {"com_mm": [1, 1, 3], "volume_mm3": 8.0},
    "support_margin_mm": 1.0})");
  const CarveReportFigures f = carveReportFigures(ok, "r.json");
  EXPECT_EQ(f.contact.hull.size(), 4u);
  EXPECT_DOUBLE_EQ(f.contact.ground_z_mm, 0.5);
  EXPECT_DOUBLE_EQ(f.predicted_com.z(), 3.0);
  EXPECT_DOUBLE_EQ(f.predicted_margin_mm, 1.0);
  for (const char* drop : {"contact", "predicted", "support_margin_mm"}) {
    nlohmann::json j = ok;
    j.erase(drop);
    try {
      carveReportFigures(j, "r.json");
      ADD_FAILURE() << drop;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kBadInput);
      EXPECT_NE(std::string(e.what()).find(drop), std::string::npos) << e.what();
    }
  }
  nlohmann::json j = ok;
  j["predicted"]["com_mm"] = {1, 2};
  EXPECT_THROW(carveReportFigures(j, "r.json"), Error);
}

TEST(GcodeCompare, MeshSectionFootprint) {
  // A box from z 1 to 3: every section is the 4 x 2 rectangle.
  const TriMesh box = testing::makeBox({0, 0, 1}, {4, 2, 3});
  const FootprintFrame f = meshSectionFootprint(box, 0.175);
  EXPECT_DOUBLE_EQ(f.ground_z_mm, 1.0);
  double area = 0.0;
  const Eigen::Vector2d c = polygonCentroid(f.hull, &area);
  EXPECT_NEAR(area, 8.0, 1e-12);
  EXPECT_NEAR((c - Eigen::Vector2d(2, 1)).norm(), 0.0, 1e-12);
  // An octahedron standing on a vertex: the section at h is a square of half-diagonal h.
  TriMesh oct;
  oct.vertices = {{0, 0, 0}, {1, 0, 1}, {0, 1, 1}, {-1, 0, 1}, {0, -1, 1}, {0, 0, 2}};
  oct.triangles = {{0, 2, 1}, {0, 3, 2}, {0, 4, 3}, {0, 1, 4},
                   {5, 1, 2}, {5, 2, 3}, {5, 3, 4}, {5, 4, 1}};
  const FootprintFrame o = meshSectionFootprint(oct, 0.5);
  polygonCentroid(o.hull, &area);
  EXPECT_NEAR(area, 2 * 0.5 * 0.5, 1e-12);
}

// Two square loops of equal mass, the second shifted 0.1 mm in x: the centre of mass is at
// (5.05, 5), 0.05 mm off the default spin axis (vertical through the first layer's footprint
// centroid, (5, 5) by symmetry), and on the yo-yo axis x through the bounding-box centre.
const char kOffAxis[] =
    "G21\nG90\nM82\nG92 E0\nG1 Z0.2 F600\nG1 X0 Y0\n"
    "G1 X10 Y0 E1\nG1 X10 Y10 E2\nG1 X0 Y10 E3\nG1 X0 Y0 E4\n"
    "G1 Z0.4\nG1 X0.1 Y0\n"
    "G1 X10.1 Y0 E5\nG1 X10.1 Y10 E6\nG1 X0.1 Y10 E7\nG1 X0.1 Y0 E8\n";

TEST(Gcode, SpinAxisPointAndComTolerance) {
  GcodeOptions o = unitArea();
  o.spin = true;
  o.max_com_offset_mm = 0.001;
  GcodeResult r = run(kOffAxis, o);
  EXPECT_NEAR(r.centre_of_mass.x(), 5.05, 1e-12);
  EXPECT_NEAR((r.spin_point - Eigen::Vector2d(5, 5)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(r.com_offset_mm, 0.05, 1e-9);
  EXPECT_FALSE(r.passed());
  o.max_com_offset_mm = 0.06;
  EXPECT_TRUE(run(kOffAxis, o).passed());
  // Through a given point: on the axis.
  o.max_com_offset_mm = 0.001;
  o.spin_point = Eigen::Vector3d(5.05, 5, 0);
  r = run(kOffAxis, o);
  EXPECT_NEAR(r.com_offset_mm, 0.0, 1e-9);
  EXPECT_TRUE(r.passed()) << r.summary();
  // About x through the bounding-box centre (y 5, z between the two beads): on the axis; the
  // figures use the permuted indices (a = x).
  o.spin_point.reset();
  o.spin_axis = 0;
  r = run(kOffAxis, o);
  EXPECT_EQ(r.spin_axis, 0);
  EXPECT_NEAR(r.axis_point.y(), 5.0, 1e-12);
  EXPECT_NEAR(r.com_offset_mm, 0.0, 1e-9);
  const Eigen::Matrix3d& I = r.inertia;
  EXPECT_NEAR(r.e_spin, (I(1, 1) * I(1, 1) + I(2, 2) * I(2, 2) + 2 * I(1, 2) * I(1, 2)) /
                            (I(0, 0) * I(0, 0)), 1e-12);
  o.spin_axis = 3;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
}

// The CLI: verify --gcode exits 0 when the print stands, 1 when it falls or the margin is
// below --min-margin, 2 for malformed G-code (one-line message with the line number).
int cli(const std::string& args, std::string* out) {
  const std::string dir = ::testing::TempDir();
  // One file per test: ctest runs the tests of this file in parallel processes.
  const std::string o = dir + "/sfcarve_gcode_cli_" +
                        ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".txt";
  const std::string cmd =
      std::string(SFCARVE_BINARY_DIR) + "/bin/sfcarve " + args + " >" + o + " 2>&1";
  const int st = std::system(cmd.c_str());
  std::ifstream f(o);
  std::stringstream ss;
  ss << f.rdbuf();
  *out = ss.str();
  std::remove(o.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(GcodeCli, VerifyGcodeExitCodes) {
  const std::string dir = ::testing::TempDir();
  const std::string square = dir + "/sfcarve_gcode_square.gcode",
                    falls = dir + "/sfcarve_gcode_falls.gcode",
                    bad = dir + "/sfcarve_gcode_bad.gcode",
                    json = dir + "/sfcarve_gcode_square.json";
  std::ofstream(square) << kSquare;
  std::ofstream(falls) << kSquare << "G1 Z0.4\nG1 X30 Y5\nG1 X40 Y5 E20\n";
  std::ofstream(bad) << "G1 Z0.2\nG1 X10 E1\nG1 X20 E\n";
  std::string out;
  EXPECT_EQ(cli("verify --gcode " + square + " --stand --json " + json, &out), 0) << out;
  EXPECT_NE(out.find("margin 5.200 mm: stands"), std::string::npos) << out;
  std::ifstream jf(json);
  const nlohmann::json j = nlohmann::json::parse(jf);
  EXPECT_NEAR(j.at("stand").at("margin_mm").get<double>(), 5.2, 1e-9);
  EXPECT_TRUE(j.at("passed").get<bool>());
  EXPECT_EQ(cli("verify --gcode " + falls + " --stand", &out), 1) << out;
  EXPECT_EQ(cli("verify --gcode " + square + " --stand --min-margin 6", &out), 1) << out;
  EXPECT_EQ(cli("verify --gcode " + bad, &out), 2) << out;
  EXPECT_NE(out.find("bad.gcode':3: word 'E' has no number"), std::string::npos) << out;
  EXPECT_EQ(cli("verify --gcode " + square + " " + square, &out), 2) << out;
  for (const std::string& f : {square, falls, bad, json}) std::remove(f.c_str());
}

// verify --gcode honours every spin option it accepts (docs/cli.md) and refuses, exit 2 with a
// one-line error, the options that are only for a mesh; a limit without its check is refused
// for a mesh too.
TEST(GcodeCli, VerifyGcodeHonoursOrRefusesEveryOption) {
  const std::string dir = ::testing::TempDir();
  const std::string g = dir + "/sfcarve_gcode_off_axis.gcode";
  std::ofstream(g) << kOffAxis;
  const std::string base = "verify --gcode " + g;
  std::string out;
  // The centre of mass is 0.05 mm off the spin axis.
  EXPECT_EQ(cli(base + " --spin --spin-tol-mm 0.001", &out), 1) << out;
  EXPECT_NE(out.find("centre of mass is 0.0500 mm from the spin axis"), std::string::npos) << out;
  EXPECT_EQ(cli(base + " --spin --spin-tol-mm 0.1", &out), 0) << out;
  EXPECT_EQ(cli(base + " --spin --spin-tol-mm 0.001 --spin-point 5.05,5,0", &out), 0) << out;
  EXPECT_EQ(cli(base + " --spin --spin-tol-mm 0.001 --axis x", &out), 0) << out;
  EXPECT_NE(out.find("axis x"), std::string::npos) << out;
  EXPECT_EQ(cli(base + " --spin --axis w", &out), 2) << out;
  // The shifted loop tilts the largest principal axis by a few hundredths of a degree.
  EXPECT_EQ(cli(base + " --spin --spin-tol-deg 0.0001", &out), 1) << out;
  for (const std::string opt : {"--layer 0.1", "--max-overhang 30", "--pixel 0.1", "--worst 2",
                                 "--up y", "--units cm", "--scale 2", "--contact-eps 0.3"}) {
    EXPECT_EQ(cli(base + " --stand --spin " + opt, &out), 2) << opt << ": " << out;
    EXPECT_EQ(out.rfind("sfcarve: error: --", 0), 0u) << opt << ": " << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << opt << ": " << out;
  }
  for (const std::string opt : {"--spin-tol-mm 0.1", "--spin-tol-deg 1", "--max-axis-angle 1",
                                 "--max-spin-energy 1", "--axis x", "--spin-point 1,2,3"}) {
    EXPECT_EQ(cli(base + " " + opt, &out), 2) << opt << ": " << out;
    EXPECT_NE(out.find("needs --spin"), std::string::npos) << opt << ": " << out;
  }
  // The G-code-only options work for G-code and are refused for a mesh.
  EXPECT_EQ(cli(base + " --spin --filament-diameter 2.85", &out), 0) << out;
  EXPECT_NE(out.find("at 2.85 mm diameter"), std::string::npos) << out;
  EXPECT_EQ(cli(base + " --spin --line-width 0.6", &out), 0) << out;
  EXPECT_EQ(cli(base + " --filament-diameter -1", &out), 2) << out;
  EXPECT_EQ(cli(base + " --min-margin 1", &out), 2) << out;
  EXPECT_NE(out.find("needs --stand"), std::string::npos) << out;
  const std::string mesh = dir + "/sfcarve_gcode_cube.stl";
  writeMesh(mesh, testing::makeBox({0, 0, 0}, {10, 10, 10}));
  EXPECT_EQ(cli("verify " + mesh + " --spin-tol-mm 0.1", &out), 2) << out;
  EXPECT_NE(out.find("needs --spin"), std::string::npos) << out;
  EXPECT_EQ(cli("verify " + mesh + " --spin --spin-tol-mm 0.1", &out), 0) << out;
  for (const std::string opt : {"--filament-diameter 1.75", "--line-width 0.4"}) {
    EXPECT_EQ(cli("verify " + mesh + " " + opt, &out), 2) << opt << ": " << out;
    EXPECT_NE(out.find("is for --gcode"), std::string::npos) << opt << ": " << out;
  }
  EXPECT_EQ(cli("verify " + mesh + " --contact-eps 0.3", &out), 2) << out;
  EXPECT_NE(out.find("needs --stand or --spin"), std::string::npos) << out;
  EXPECT_EQ(cli("verify " + mesh + " --stand --contact-eps 0.3", &out), 0) << out;
  // --slicer / --first-layer-height set the contact section at half the slicer's first layer
  // (PrusaSlicer 0.35 mm, Cura 0.2 mm): on a frustum standing on its small face, whose
  // section grows with the height, each gives the support polygon of that --contact-eps.
  TriMesh frustum;
  for (int c = 0; c < 8; ++c) {
    const double h = c & 4 ? 10.0 : 0.0, r = c & 4 ? 10.0 : 1.0;
    frustum.vertices.emplace_back((c & 1 ? r : -r) + (c & 4 ? 3.0 : 0.0), c & 2 ? r : -r, h);
  }
  const TriMesh box = testing::makeBox({0, 0, 0}, {1, 1, 1});
  frustum.triangles = box.triangles;  // the box's corner numbering and faces
  const std::string fr = dir + "/sfcarve_gcode_frustum.stl";
  writeMesh(fr, frustum);
  const auto standLine = [&](const std::string& opts) {
    std::string o;
    EXPECT_EQ(cli("verify " + fr + " --stand " + opts, &o), 1) << opts << ": " << o;  // falls
    const size_t at = o.find("stand: support polygon");
    return at == std::string::npos ? "none: " + o : o.substr(at, o.find('\n', at) - at);
  };
  const std::string eps_prusa = standLine("--contact-eps 0.175"),
                    eps_cura = standLine("--contact-eps 0.1"), eps_half = standLine("--contact-eps 0.25");
  EXPECT_NE(eps_prusa, eps_cura);
  EXPECT_NE(eps_cura, eps_half);
  EXPECT_EQ(standLine(""), eps_prusa);
  EXPECT_EQ(standLine("--slicer prusaslicer"), eps_prusa);
  EXPECT_EQ(standLine("--slicer cura"), eps_cura);
  EXPECT_EQ(standLine("--first-layer-height 0.5"), eps_half);
  EXPECT_EQ(standLine("--slicer cura --first-layer-height 0.5"), eps_half);
  for (const std::string bad : {"--slicer foo", "--slicer cura --contact-eps 0.1",
                                "--first-layer-height 0"}) {
    EXPECT_EQ(cli("verify " + fr + " --stand " + bad, &out), 2) << bad << ": " << out;
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << bad << ": " << out;
  }
  EXPECT_EQ(cli("verify " + fr + " --slicer cura", &out), 2) << out;
  EXPECT_NE(out.find("needs --stand or --spin"), std::string::npos) << out;
  EXPECT_EQ(cli(base + " --stand --slicer cura", &out), 2) << out;
  EXPECT_NE(out.find("is for a mesh"), std::string::npos) << out;
  std::remove(g.c_str());
  std::remove(mesh.c_str());
  std::remove(fr.c_str());
}

}  // namespace
}  // namespace sfcarve
