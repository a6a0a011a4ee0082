// The scan-like sample (vdb_samples/scan.obj: uneven curved underside, 3 missing triangles):
// it cannot stand without a base cut (exit 3, and the message names the cut that would help);
// with --base-cut auto it stands with the required margin, verified on the written mesh; no
// cut much smaller than the chosen one reaches the margin; the open input keeps its own
// triangles (the outer surface is not rebuilt from the level set).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sfcarve/carve/base_cut_search.h"
#include "sfcarve/geometry/body.h"
#include "sfcarve/carve/carve.h"
#include "sfcarve/io/mesh_io.h"
#include "sfcarve/geometry/topology.h"
#include "sfcarve/check/verify.h"
#include "test_cli.h"

namespace sfcarve {
namespace {
namespace fs = std::filesystem;

// A coarser lattice than the default keeps the test short; the figures are of these options.
const char* kCell = "1.5";

fs::path work() {
  const fs::path d = fs::temp_directory_path() / "sfcarve_base_cut_search_test" /
                     ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::create_directories(d);
  return d;
}

fs::path scanPath() { return fs::path(SFCARVE_SOURCE_DIR) / "vdb_samples" / "scan.obj"; }

using testing::CliRun;
CliRun runCli(const std::string& args) { return testing::runSfcarve(args, work()); }

nlohmann::json readJson(const fs::path& p) {
  std::ifstream f(p);
  return nlohmann::json::parse(f);
}

TEST(BaseCutSearch, ScanSampleWithoutCutExitsThreeAndNamesACutDepth) {
  ASSERT_TRUE(fs::exists(scanPath()));
  const fs::path out = work() / "out";
  fs::remove_all(out);
  const CliRun r = runCli("carve " + scanPath().string() + " --cell " + kCell + " -o " + out.string());
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("cannot be balanced by carving alone"), std::string::npos) << r.err;
  // No std::regex here: GCC 12's <regex> trips -Wmaybe-uninitialized in the sanitizer build.
  const std::string key = "base cut of at least ";
  const size_t at = r.err.find(key);
  ASSERT_NE(at, std::string::npos) << r.err;
  const double named = std::stod(r.err.substr(at + key.size()));
  EXPECT_GT(named, 0.0);
  EXPECT_LE(named, 3.0);
  const auto j = readJson(out / "scan.json");
  ASSERT_TRUE(j.contains("base_cut_hint"));
  EXPECT_FALSE(j["goal_reached"].get<bool>());
  EXPECT_NEAR(j["base_cut_hint"]["idealized_depth_mm"].get<double>(), named, 1e-3 * named + 1e-3);
  EXPECT_LT(j["support_margin_mm"].get<double>(), 1.0);
}

TEST(BaseCutSearch, AutoCutStandsWithTheMarginAndNothingMuchSmallerDoes) {
  const fs::path out = work() / "out";
  fs::remove_all(out);
  const CliRun r = runCli("carve " + scanPath().string() + " --cell " + kCell +
                       " --base-cut auto -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = readJson(out / "scan.json");
  ASSERT_TRUE(j.contains("base_cut"));
  const double chosen = j["base_cut"]["depth_mm"].get<double>();
  EXPECT_GT(chosen, 0.0);
  EXPECT_LE(chosen, 3.0);
  EXPECT_DOUBLE_EQ(j["base_cut_search"]["chosen_depth_mm"].get<double>(), chosen);
  EXPECT_GT(j["base_cut"]["removed_volume_mm3"].get<double>(), 0.0);
  EXPECT_GT(j["base_cut"]["cap_area_mm2"].get<double>(), 0.0);
  EXPECT_GE(j["base_cut_search"]["trials"].size(), 2u);
  // The written mesh: closed, oriented, support-free and standing with at least 1 mm, by the
  // independent checker (CLI and library).
  const fs::path stl = out / "scan.stl";
  const CliRun v = runCli("verify " + stl.string() + " --stand --min-margin 1");
  EXPECT_EQ(v.code, 0) << v.out << v.err;
  const MeshReadResult back = readMesh(stl.string());
  EXPECT_TRUE(back.topology.closed());
  EXPECT_TRUE(back.topology.oriented());
  VerifyOptions vo;
  vo.stand = true;
  const VerifyReport vr = verifyMesh(back.mesh, vo);
  EXPECT_TRUE(vr.passed()) << vr.summary();
  EXPECT_GE(vr.stand.margin_mm, 1.0);
  // The contact region is the cap: its area is at least the cap's.
  EXPECT_GE(vr.stand.support_area_mm2, 0.99 * j["base_cut"]["cap_area_mm2"].get<double>());

  // Cut depths in 0.1 mm steps up to 0.2 mm below the chosen one: none reaches the margin
  // (full carves, same options as the CLI run).
  PrepareOptions po;
  po.lattice.cell_mm = std::stod(kCell);
  CarveOptions co;
  for (double d = 0.1; d <= chosen - 0.2 + 1e-9; d += 0.1) {
    po.base_cut.depth_mm = d;
    const PrepareResult m = prepare(scanPath().string(), po);
    const CarveResult c = carve(m, co);
    EXPECT_LT(c.margin_mm, co.min_margin_mm) << "a cut of " << d << " mm already reaches it";
  }
}

TEST(BaseCutSearch, OpenInputKeepsItsTrianglesAndTheCutMeshIsClosed) {
  const MeshReadResult in = readMesh(scanPath().string());
  ASSERT_FALSE(in.topology.closed());  // the sample has holes
  PrepareOptions po;
  po.lattice.cell_mm = 2.0;
  const PrepareResult m = prepare(scanPath().string(), po);
  EXPECT_FALSE(m.outer_rebuilt);
  EXPECT_LE(m.outer.triangles.size(), 2 * in.mesh.triangles.size());
  const MeshTopology t = analyzeTopology(m.outer);
  EXPECT_TRUE(t.closed() && t.oriented());
  po.base_cut.depth_mm = 0.8;
  const PrepareResult c = prepare(scanPath().string(), po);
  EXPECT_TRUE(c.base_cut_applied);
  EXPECT_FALSE(c.outer_rebuilt);
  EXPECT_LE(c.outer.triangles.size(), 2 * in.mesh.triangles.size());
  const MeshTopology tc = analyzeTopology(c.outer);
  EXPECT_TRUE(tc.closed() && tc.oriented());
  Eigen::Vector3d lo, hi;
  c.outer.bounds(&lo, &hi);
  EXPECT_DOUBLE_EQ(lo.z(), c.base_cut.plane_z);
  // Removed volume: the filled input minus the cut mesh (independent of the cut's own sum).
  EXPECT_NEAR(c.base_cut.removed_volume_mm3, m.body.v - c.body.v, 1e-6 * m.body.v);
}

}  // namespace
}  // namespace sfcarve
