// What is printed must stand: the tower sample through a real slicer (PrusaSlicer 2.5, the
// Debian package `prusa-slicer`, headless command line, no display needed).
//   (a) The solid tower sliced at 100% infill: the centre of mass of the extruded filament
//       (verify --gcode's measure) is the mesh's, and the first-layer footprint is the mesh's
//       section at the first layer's slicing height.
//   (b) The tower carved to .3mf and sliced with PrusaSlicer's defaults (no option of ours):
//       the 3MF's per-object settings are applied (solid interior, not the default 20%), and
//       `verify --gcode --stand` passes with at least half the predicted margin.
//   (c) The tower carved for 20% sparse infill (--infill 0.2 --cell 3) and sliced at 20%: the
//       printed centre of mass and volume are the print model's (print_model.h), and an
//       independent G-code reader (tests/gcode_reader.py) agrees with verify --gcode.
// Without prusa-slicer the tests fail and say how to get it (scripts/test.sh installs it).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "sfcarve/geometry/body.h"
#include "sfcarve/check/gcode.h"
#include "sfcarve/check/gcode_compare.h"
#include "sfcarve/io/mesh_io.h"
#include "test_cli.h"
#include "test_slicers.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {
namespace fs = std::filesystem;

const std::string kCli = SFCARVE_BINARY_DIR "/bin/sfcarve";
const fs::path kTower = fs::path(SFCARVE_SOURCE_DIR) / "vdb_samples" / "tower.obj";

fs::path work() { return testing::slicerWorkDir("sfcarve_slicer_"); }
void clean(const fs::path& dir) { testing::cleanSlicerWorkDir(dir); }
std::string slurp(const fs::path& p) { return testing::slurpFile(p); }
int sh(const std::string& cmd, const fs::path& log) { return testing::shellToLog(cmd, log); }

bool haveSlicer() { return std::system("command -v prusa-slicer >/dev/null 2>&1") == 0; }

#define REQUIRE_SLICER()                                                                     \
  if (!haveSlicer())                                                                         \
  FAIL() << "prusa-slicer is not installed: scripts/test.sh installs it (Debian package "    \
            "prusa-slicer, e.g. apt-get install -y --no-install-recommends prusa-slicer)"

// PrusaSlicer with its settings in a private directory (not the user's), errors only.
// `options` are print settings; empty = the slicer's defaults.
void slice(const fs::path& in, const fs::path& gcode, const std::string& options,
           const fs::path& dir) {
  const fs::path log = dir / (gcode.filename().string() + ".log");
  const std::string cmd = "prusa-slicer --datadir " + (dir / "prusa-datadir").string() +
                          " --loglevel 1 --export-gcode " + options + " " + in.string() +
                          " -o " + gcode.string();
  ASSERT_EQ(sh(cmd, log), 0) << cmd << "\n" << slurp(log);
  ASSERT_TRUE(fs::exists(gcode)) << cmd << "\n" << slurp(log);
}

// The value of "; key = value" in the G-code's configuration block.
std::string configValue(const std::string& gcode, const std::string& key) {
  const std::string tag = "\n; " + key + " = ";
  const size_t at = gcode.rfind(tag);
  if (at == std::string::npos) return "";
  const size_t from = at + tag.size();
  return gcode.substr(from, gcode.find('\n', from) - from);
}

TEST(PrusaSlicer, SolidTowerCentreOfMassAndFootprintMatchTheMesh) {
  REQUIRE_SLICER();
  const fs::path dir = work();
  const fs::path gcode = dir / "tower_solid.gcode";
  slice(kTower, gcode, "--fill-density 100% --fill-pattern rectilinear", dir);
  if (HasFatalFailure()) return;
  const std::string text = slurp(gcode);
  ASSERT_EQ(configValue(text, "fill_density"), "100%");

  const GcodeResult printed = analyzeGcodeFile(gcode.string());
  const TriMesh mesh = readMesh(kTower.string()).mesh;
  const Moments body = meshMoments(mesh);
  // The first layer is sliced at half its height (nozzle z of the first layer / 2).
  const double slice_height = printed.first_layer_nozzle_z_mm / 2.0;
  ASSERT_GT(slice_height, 0.0);
  const FootprintFrame section = meshSectionFootprint(mesh, slice_height);
  const Eigen::Vector3d t = placementTranslation(printed, section);
  const Eigen::Vector3d com = printed.centre_of_mass + t;
  const double dist = (com - body.centreOfMass()).norm();
  double section_area = 0.0;
  polygonCentroid(section.hull, &section_area);
  const double area_error = printed.footprint_area_mm2 / section_area - 1.0;
  // The contact band the carve uses (0.1 mm) is narrower than the slicer's first layer on
  // this model's rounded bottom edge: reported, not asserted.
  const ContactRegion band = contactRegion(mesh);
  std::printf(
      "solid tower: filament %.2f mm = %.1f mm^3 (mesh %.1f mm^3); com printed (%.4f, %.4f, "
      "%.4f) mesh (%.4f, %.4f, %.4f): distance %.4f mm; footprint %.3f mm^2, mesh section at "
      "%.3f mm %.3f mm^2 (%+.2f%%), contact band %.3f mm^2\n",
      printed.filament_mm, printed.volume_mm3, body.v, com.x(), com.y(), com.z(),
      body.centreOfMass().x(), body.centreOfMass().y(), body.centreOfMass().z(), dist,
      printed.footprint_area_mm2, slice_height, section_area, 100 * area_error, band.area_mm2);
  EXPECT_LT(dist, 0.05);
  EXPECT_LT(std::abs(area_error), 0.01);
  // Solid: the filament is the body's volume within a few percent (overlaps, rounding).
  EXPECT_NEAR(printed.volume_mm3 / body.v, 1.0, 0.03);
  if (!HasFailure()) clean(dir);
}

TEST(PrusaSlicer, CarvedTowerThreeMfCarriesItsSettingsAndStands) {
  REQUIRE_SLICER();
  const fs::path dir = work();
  const fs::path out = dir / "carve";
  const fs::path carve_log = dir / "carve.log";
  const std::string carve = kCli + " carve " + kTower.string() + " --goal stand --format 3mf -o " +
                            out.string();
  ASSERT_EQ(sh(carve, carve_log), 0) << carve << "\n" << slurp(carve_log);
  const fs::path threemf = out / "tower.3mf", report = out / "tower.json";
  ASSERT_TRUE(fs::exists(threemf));

  const fs::path gcode = dir / "tower_carved.gcode";
  slice(threemf, gcode, "", dir);  // no print option of ours: PrusaSlicer's defaults
  if (HasFatalFailure()) return;
  const std::string text = slurp(gcode);
  // PrusaSlicer's configuration block lists the global settings only: still its default
  // 20% infill and 3 perimeters. The 3MF's per-object settings override them for the
  // object, which the extruded volume shows (20% infill would print about 2/3 of it).
  EXPECT_EQ(configValue(text, "fill_density"), "20%");

  const fs::path json = dir / "verify.json", vlog = dir / "verify.log";
  const std::string verify = kCli + " verify --gcode " + gcode.string() +
                             " --stand --spin --report " + report.string() + " --json " +
                             json.string();
  const int rc = sh(verify, vlog);
  std::printf("%s", slurp(vlog).c_str());
  EXPECT_EQ(rc, 0) << verify;
  ASSERT_TRUE(fs::exists(json)) << slurp(vlog);
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  const nlohmann::json& c = j.at("comparison");
  const double predicted_margin = c.at("predicted_margin_mm").get<double>();
  const double printed_margin = j.at("stand").at("margin_mm").get<double>();
  const double predicted_volume = c.at("predicted_volume_mm3").get<double>();
  const double printed_volume = c.at("printed_volume_mm3").get<double>();
  std::printf("carved tower: margin predicted %.3f printed %.3f (on the carve's polygon %.3f) mm; "
              "volume predicted %.1f printed %.1f mm^3; com distance %.4f mm\n",
              predicted_margin, printed_margin, c.at("printed_margin_on_contact_mm").get<double>(),
              predicted_volume, printed_volume, c.at("com_distance_mm").get<double>());
  ASSERT_GT(predicted_margin, 0.0);
  EXPECT_TRUE(j.at("stand").at("stands").get<bool>());
  EXPECT_GE(printed_margin, 0.5 * predicted_margin);
  EXPECT_GE(c.at("printed_margin_on_contact_mm").get<double>(), 0.5 * predicted_margin);
  // The carried fill_density = 100%: the printed volume is the carved body's.
  EXPECT_NEAR(printed_volume / predicted_volume, 1.0, 0.05);
  if (!HasFailure()) clean(dir);
}

// Measured (docs/results.md, PrusaSlicer 2.5): com error xy 0.047 mm and printed volume +3.7%
// at --cell 3 (0.06-0.18 mm and -0.3..+7.6% over the cells 1.5, 2.9, 3, 4); before the solid
// caps and the non-carvable neighbours it was 0.81 mm and +19%.
TEST(PrusaSlicer, SparseInfillCarvePrintsWherePredicted) {
  REQUIRE_SLICER();
  const fs::path dir = work();
  const fs::path out = dir / "carve";
  const fs::path carve_log = dir / "carve.log";
  const std::string carve = kCli + " carve " + kTower.string() +
                            " --goal stand --infill 0.2 --cell 3 -o " + out.string();
  const int carve_rc = sh(carve, carve_log);
  // 3: the goal's 1 mm margin is not reached (the print does not reach it either).
  ASSERT_TRUE(carve_rc == 0 || carve_rc == 3) << carve << "\n" << slurp(carve_log);
  const fs::path stl = out / "tower.stl", report = out / "tower.json";
  ASSERT_TRUE(fs::exists(stl));

  const fs::path gcode = dir / "tower_sparse.gcode";
  slice(stl, gcode, "--fill-density 20%", dir);
  if (HasFatalFailure()) return;
  ASSERT_EQ(configValue(slurp(gcode), "fill_density"), "20%");

  const fs::path json = dir / "verify.json", vlog = dir / "verify.log";
  const std::string verify = kCli + " verify --gcode " + gcode.string() + " --stand --report " +
                             report.string() + " --json " + json.string();
  sh(verify, vlog);  // its exit status is the stand verdict, checked below against the carve's
  ASSERT_TRUE(fs::exists(json)) << slurp(vlog);
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  const nlohmann::json& c = j.at("comparison");
  const double xy = c.at("com_xy_distance_mm").get<double>();
  const double predicted_volume = c.at("predicted_volume_mm3").get<double>();
  const double printed_volume = c.at("printed_volume_mm3").get<double>();
  const double predicted_margin = c.at("predicted_margin_mm").get<double>();
  const double printed_on_contact = c.at("printed_margin_on_contact_mm").get<double>();
  std::printf("sparse tower: com xy error %.3f mm; volume predicted %.1f printed %.1f mm^3; "
              "margin predicted %.3f printed on the carve's polygon %.3f mm\n",
              xy, predicted_volume, printed_volume, predicted_margin, printed_on_contact);
  EXPECT_LT(xy, 0.3);
  EXPECT_NEAR(printed_volume / predicted_volume, 1.0, 0.10);
  EXPECT_NEAR(printed_on_contact, predicted_margin, 0.3);
  // The independent G-code reader (tests/gcode_reader.py, no shared code) agrees with verify on
  // the margin and the footprint.
  const fs::path ind = dir / "reader.json";
  const std::string read = "python3 " SFCARVE_SOURCE_DIR "/tests/gcode_reader.py " +
                           gcode.string();
  ASSERT_EQ(sh(read, ind), 0) << read << "\n" << slurp(ind);
  const nlohmann::json r = nlohmann::json::parse(slurp(ind));
  EXPECT_EQ(r.at("slicer").get<std::string>(), "prusaslicer");
  EXPECT_NEAR(r.at("margin_mm").get<double>(), j.at("stand").at("margin_mm").get<double>(), 0.2);
  EXPECT_NEAR(r.at("footprint_area_mm2").get<double>() /
                  j.at("first_layer").at("footprint_area_mm2").get<double>(),
              1.0, 0.02);
  if (!HasFailure()) clean(dir);
}

// An open scan-like model (a lumpy blob with a rounded underside, its top not scanned, small
// holes, stray triangles on edges): repaired, carved to 3MF (which carries 100 % infill) and
// sliced with PrusaSlicer's defaults. The carve's contact is the section PrusaSlicer prints as
// its first layer (at half its 0.35 mm height), so the margin it predicts is the printed one
// within 0.5 mm.
TEST(PrusaSlicer, OpenScanLikeModelStandsAsPredicted) {
  REQUIRE_SLICER();
  const fs::path dir = work();
  const TriMesh blob = testing::makeLumpyBlob(4, 0.45);
  Eigen::Vector3d lo, hi;
  blob.bounds(&lo, &hi);
  const TriMesh scan = testing::withScanDefects(
      blob, [&](const Eigen::Vector3d& p) { return p.z() > hi.z() - 2.0; }, 300, 30, 7);
  const fs::path in = dir / "scanlike.obj", out = dir / "carve", carve_log = dir / "carve.log";
  testing::writeObjFile(in, scan);
  const std::string carve = kCli + " carve " + in.string() +
                            " --goal stand --cell 2 --format 3mf -o " + out.string();
  const int crc = sh(carve, carve_log);
  ASSERT_TRUE(crc == 0 || crc == 3) << carve << "\n" << slurp(carve_log);
  EXPECT_NE(slurp(carve_log).find("repair:"), std::string::npos) << slurp(carve_log);
  const fs::path gcode = dir / "scanlike.gcode";
  slice(out / "scanlike.3mf", gcode, "", dir);
  if (HasFatalFailure()) return;
  const fs::path json = dir / "verify.json", vlog = dir / "verify.log";
  const std::string verify = kCli + " verify --gcode " + gcode.string() + " --stand --report " +
                             (out / "scanlike.json").string() + " --json " + json.string();
  sh(verify, vlog);
  std::printf("%s", slurp(vlog).c_str());
  ASSERT_TRUE(fs::exists(json)) << slurp(vlog);
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  const nlohmann::json& c = j.at("comparison");
  const double predicted = c.at("predicted_margin_mm").get<double>();
  const double printed = j.at("stand").at("margin_mm").get<double>();
  std::printf("open scan-like model: margin predicted %.3f printed %.3f mm; footprint printed "
              "%.2f contact %.2f mm^2\n",
              predicted, printed, c.at("footprint_area_mm2").get<double>(),
              c.at("contact_area_mm2").get<double>());
  EXPECT_NEAR(printed, predicted, 0.5);
  EXPECT_NEAR(c.at("footprint_area_mm2").get<double>() / c.at("contact_area_mm2").get<double>(),
              1.0, 0.1);
  if (!HasFailure()) clean(dir);
}

}  // namespace
}  // namespace sfcarve
