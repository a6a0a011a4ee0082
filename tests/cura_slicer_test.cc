// What is printed must stand, as Cura prints it: the tower sample carved for Cura and sliced by
// CuraEngine 4.13 (Debian packages `cura-engine`; the printer definitions come with `cura`),
// headless, with the Creality Ender-3 definition and the values Cura's GUI resolves for it
// passed explicitly (the engine does not evaluate the GUI's formulas; without them it prints
// 0.1 mm layers): 0.2 mm layers, 2 walls of 0.4 mm, 4 top and 4 bottom layers; 1.75 mm
// filament (the Ender-3's; the engine's extruder default is 2.85).
//   (a) 100 % infill (lines, infill_line_distance 0.4): the default carve stands, the printed
//       centre of mass is within 0.3 mm of the prediction and the volume within 10 %.
//   (b) 20 % grid infill (infill_line_distance 4.0) carved with --infill 0.2 --slicer cura:
//       the same.
// In both, an independent G-code reader (tests/gcode_reader.py, no shared code) agrees with
// verify --gcode on the margin (0.2 mm) and the footprint (2 %).
// Without CuraEngine or the definitions the tests fail and say how to get them (scripts/test.sh
// installs them).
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

#include "test_cli.h"
#include "test_slicers.h"

namespace sfcarve {
namespace {
namespace fs = std::filesystem;

const std::string kCli = SFCARVE_BINARY_DIR "/bin/sfcarve";
const fs::path kTower = fs::path(SFCARVE_SOURCE_DIR) / "vdb_samples" / "tower.obj";
const fs::path kReader = fs::path(SFCARVE_SOURCE_DIR) / "tests" / "gcode_reader.py";
const fs::path kDefs = "/usr/share/cura/resources/definitions";
// The values Cura's GUI resolves for an Ender-3 at 0.2 mm (global settings: before -e0).
const char kGuiValues[] =
    "-s layer_height=0.2 -s layer_height_0=0.2 -s wall_line_count=2 -s line_width=0.4 "
    "-s top_layers=4 -s bottom_layers=4";

fs::path work() { return testing::slicerWorkDir("sfcarve_cura_"); }
void clean(const fs::path& dir) { testing::cleanSlicerWorkDir(dir); }
std::string slurp(const fs::path& p) { return testing::slurpFile(p); }
int sh(const std::string& cmd, const fs::path& log) { return testing::shellToLog(cmd, log); }

bool haveCura() {
  return std::system("command -v CuraEngine >/dev/null 2>&1") == 0 &&
         fs::exists(kDefs / "fdmprinter.def.json") && fs::exists(kDefs / "creality_ender3.def.json");
}

#define REQUIRE_CURA()                                                                       \
  if (!haveCura())                                                                           \
  FAIL() << "CuraEngine or Cura's printer definitions are missing: scripts/test.sh installs " \
            "them (Debian packages cura-engine and cura, apt-get install -y cura-engine cura)"

void slice(const fs::path& stl, const fs::path& gcode, const std::string& infill,
           const fs::path& dir) {
  const std::string d = kDefs.string();
  const std::string cmd = "CuraEngine slice -j " + d + "/fdmprinter.def.json -j " + d +
                          "/creality_ender3.def.json -s machine_extruder_count=1 " + kGuiValues +
                          " " + infill + " -e0 -j " + d +
                          "/fdmextruder.def.json -s material_diameter=1.75 -s center_object=true"
                          " -l " + stl.string() + " -o " + gcode.string();
  const fs::path log = dir / (gcode.filename().string() + ".log");
  ASSERT_EQ(sh(cmd, log), 0) << cmd << "\n" << slurp(log).substr(0, 2000);
  ASSERT_TRUE(fs::exists(gcode)) << cmd;
}

// Carves (exit 0: the goal's margin is reached), slices with Cura at `infill`, and checks the
// print against the carve's prediction and the independent reader.
void carveSliceCheck(const std::string& carve_args, const std::string& infill) {
  const fs::path dir = work();
  const fs::path out = dir / "carve";
  const std::string carve = kCli + " carve " + kTower.string() + " --goal stand " + carve_args +
                            " -o " + out.string();
  ASSERT_EQ(sh(carve, dir / "carve.log"), 0) << carve << "\n" << slurp(dir / "carve.log");
  const fs::path gcode = dir / "tower.gcode", report = out / "tower.json";
  slice(out / "tower.stl", gcode, infill, dir);
  if (::testing::Test::HasFatalFailure()) return;

  const fs::path json = dir / "verify.json", vlog = dir / "verify.log";
  const std::string verify = kCli + " verify --gcode " + gcode.string() + " --stand --report " +
                             report.string() + " --json " + json.string();
  const int rc = sh(verify, vlog);
  std::printf("%s", slurp(vlog).c_str());
  EXPECT_EQ(rc, 0) << verify;  // stands
  ASSERT_TRUE(fs::exists(json)) << slurp(vlog);
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  EXPECT_EQ(j.at("slicer").get<std::string>(), "cura");
  const nlohmann::json& c = j.at("comparison");
  const double com = c.at("com_distance_mm").get<double>();
  const double predicted_volume = c.at("predicted_volume_mm3").get<double>();
  const double printed_volume = c.at("printed_volume_mm3").get<double>();
  const double margin = j.at("stand").at("margin_mm").get<double>();
  const double footprint = j.at("first_layer").at("footprint_area_mm2").get<double>();
  EXPECT_TRUE(j.at("stand").at("stands").get<bool>());
  EXPECT_GT(margin, 0.0);
  EXPECT_LT(com, 0.3);
  EXPECT_NEAR(printed_volume / predicted_volume, 1.0, 0.10);
  // The carve's contact is Cura's first layer (the section at half its 0.2 mm first layer):
  // the same area as the printed footprint, and the margin predicted on it is the printed one.
  EXPECT_NEAR(c.at("contact_area_mm2").get<double>() / footprint, 1.0, 0.01);
  EXPECT_NEAR(c.at("predicted_margin_mm").get<double>(), margin, 0.5);

  // The independent reader.
  const fs::path ind = dir / "reader.json";
  const std::string read = "python3 " + kReader.string() + " " + gcode.string();
  ASSERT_EQ(sh(read, ind), 0) << read << "\n" << slurp(ind);
  const nlohmann::json r = nlohmann::json::parse(slurp(ind));
  std::printf("cura %s: com error %.3f mm, volume predicted %.1f printed %.1f mm^3; margin %.3f "
              "(reader %.3f) mm, footprint %.2f (reader %.2f) mm^2\n",
              infill.c_str(), com, predicted_volume, printed_volume, margin,
              r.at("margin_mm").get<double>(), footprint,
              r.at("footprint_area_mm2").get<double>());
  EXPECT_EQ(r.at("slicer").get<std::string>(), "cura");
  EXPECT_NEAR(r.at("margin_mm").get<double>(), margin, 0.2);
  EXPECT_NEAR(r.at("footprint_area_mm2").get<double>() / footprint, 1.0, 0.02);
  EXPECT_NEAR(r.at("volume_mm3").get<double>() / printed_volume, 1.0, 0.02);
  if (!::testing::Test::HasFailure()) clean(dir);
}

TEST(Cura, SolidCarveStandsAsPrintedAtFullInfill) {
  REQUIRE_CURA();
  carveSliceCheck("--slicer cura",
                  "-s infill_sparse_density=100 -s infill_line_distance=0.4 -s infill_pattern=lines");
}

TEST(Cura, CarveForCuraStandsAsPrintedAtTwentyPercent) {
  REQUIRE_CURA();
  carveSliceCheck("--infill 0.2 --slicer cura",
                  "-s infill_sparse_density=20 -s infill_line_distance=4.0 -s infill_pattern=grid");
}

}  // namespace
}  // namespace sfcarve
