// The scan-like sample (vdb_samples/scan.obj: uneven curved underside, 3 missing triangles):
// it cannot stand without a base cut (exit 3, and the message names the cut that would help);
// with --base-cut auto it stands with the required margin, verified on the written mesh; no
// cut much smaller than the chosen one reaches the margin; the open input keeps its own
// triangles (the outer surface is not rebuilt from the level set). Only "nothing left to carve"
// ends a trial quietly; every other error during the search propagates.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sfcarve/carve/base_cut_search.h"
#include "sfcarve/geometry/body.h"
#include "sfcarve/carve/carve.h"
#include "sfcarve/goals/stand.h"
#include "sfcarve/io/mesh_io.h"
#include "sfcarve/geometry/topology.h"
#include "sfcarve/check/verify.h"
#include "sfcarve/core/error.h"
#include "sfcarve/core/run_context.h"
#include "test_cli.h"
#include "test_meshes.h"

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
    EXPECT_LT(c.margin_mm, StandGoal().options().min_margin_mm) << "a cut of " << d << " mm already reaches it";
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

// One surface for every decision, on a dirty scan-like model (open underside, small holes,
// stray triangles on edges): the solid scan's margin at a depth (the cut of the prepared,
// repaired, uncut surface) is the uncarved margin of the model prepared with that cut, which the
// idealized bisection and the carves use, and of its carve; and a carve that misses the margin
// never stands worse than its uncarved model.
TEST(BaseCutSearch, SolidScanBisectionAndCarvesMeasureOneSurface) {
  const TriMesh blob = testing::makeLumpyBlob(4, 0.8);
  Eigen::Vector3d lo, hi;
  blob.bounds(&lo, &hi);
  const TriMesh scan = testing::withScanDefects(
      blob, [&](const Eigen::Vector3d& p) { return p.z() < lo.z() + 1.0 && p.x() > 2; }, 200, 30,
      5);
  const fs::path path = work() / "scanlike.obj";
  testing::writeObjFile(path, scan);
  PrepareOptions po;
  po.lattice.cell_mm = 2.0;
  const CarveOptions co;
  const PrepareResult uncut = prepare(path.string(), po);
  EXPECT_TRUE(uncut.repair.changed);
  for (const double d : {0.3, 1.0, 2.0}) {
    const double solid = solidMarginAfterCut(uncut.outer, d, co.contactOptions());
    po.base_cut.depth_mm = d;
    const PrepareResult m = prepare(path.string(), po);
    const ContactRegion c = contactRegion(m.outer, co.contactOptions());
    EXPECT_NEAR(signedMargin(c.hull, m.body.centreOfMass().head<2>()), solid, 1e-9) << d;
    const CarveResult r = carve(m, co);
    EXPECT_NEAR(signedMargin(r.contact.hull, r.input.com.head<2>()), solid, 1e-9) << d;
    if (r.margin_mm < StandGoal().options().min_margin_mm) {
      EXPECT_GE(r.margin_mm, solid - 1e-9) << d;
    }
  }
}

// A box on its base, uncarved margin 10 mm. A target at its edge pulls a carve's centre of
// mass off centre and a 15 mm margin cannot be reached: the carve would stand worse than the
// box itself, so the box is the result, uncarved.
TEST(BaseCutSearch, ACarveIsNeverWorseThanTheUncarvedModel) {
  const fs::path path = work() / "box.obj";
  testing::writeObjFile(path, testing::makeBox({0, 0, 0}, {20, 20, 30}));
  PrepareOptions po;
  po.lattice.cell_mm = 2.5;
  const PrepareResult m = prepare(path.string(), po);
  CarveOptions co;
  StandGoal::Options so;
  so.target = Eigen::Vector2d(19, 10);
  so.min_margin_mm = 15;
  co.goal = std::make_shared<StandGoal>(so);
  const CarveResult r = carve(m, co);
  EXPECT_TRUE(r.used_uncarved);
  EXPECT_FALSE(r.goal_reached);
  EXPECT_NEAR(r.margin_mm, 10.0, 1e-6);
  EXPECT_EQ(r.void_volume_mm3, 0.0);
  EXPECT_NEAR(r.measured.v, 20.0 * 20.0 * 30.0, 1e-6);
}

// A block leaning so far that no cut lets it stand with an 11 mm margin (its base is 20 mm
// wide): every trial of a search runs, none reaches. 3 mm cells: a few hundred, quick.
struct Leaning {
  fs::path path;
  PrepareOptions po;
  CarveOptions co;
  BaseCutSearchOptions bs;
};
Leaning leaning() {
  Leaning l;
  l.path = work() / "leaning.obj";
  testing::writeLeaningBlockObj(l.path, 30, 12);
  l.po.lattice.cell_mm = 3.0;
  StandGoal::Options so;
  so.min_margin_mm = 11.0;
  l.co.goal = std::make_shared<StandGoal>(so);
  l.bs.max_cut_mm = 3.0;
  l.bs.step_mm = 0.5;
  return l;
}

// Cuts up to and beyond the model's height: the solid scan stops where the cut removes the
// model, and a depth with nothing left counts as not reaching (no error).
TEST(BaseCutSearch, NothingLeftToCarveEndsTheTrialsQuietly) {
  Leaning l = leaning();
  l.bs.max_cut_mm = 14.0;  // the block is 12 mm high
  const PrepareResult m = prepare(l.path.string(), l.po);
  BaseCutSearchResult r;
  ASSERT_NO_THROW(r = boundBaseCut(l.path.string(), l.po, l.co, m.outer, l.bs));
  EXPECT_FALSE(r.solid_depth_mm);
  EXPECT_FALSE(r.idealized_depth_mm);
  ASSERT_FALSE(r.trials.empty());
  EXPECT_LT(r.trials.back().depth_mm, 14.0 + 1e-9);
  double deepest_solid = 0;
  for (const auto& t : r.trials)
    if (t.kind == "solid") deepest_solid = std::max(deepest_solid, t.depth_mm);
  EXPECT_LT(deepest_solid, 12.0) << "a solid margin after a cut that removes the model";
  EXPECT_GT(deepest_solid, 11.0) << "the scan stopped before the top";
  EXPECT_EQ(r.trials.back().kind, "idealized");
  EXPECT_TRUE(std::isinf(r.trials.back().margin_mm));
}

// Any other error inside a trial (after the uncut carve, in the first idealized trial's
// prepare) propagates out of the search: an I/O error, an internal error, a cancel, a bad
// input (the file removed meanwhile).
TEST(BaseCutSearch, OtherErrorsDuringTheSearchPropagate) {
  const Leaning l = leaning();
  enum class Inject { kIo, kInternal, kCancel, kFileGone };
  for (Inject inject : {Inject::kIo, Inject::kInternal, Inject::kCancel, Inject::kFileGone}) {
    const fs::path copy = work() / "leaning_copy.obj";
    fs::copy_file(l.path, copy, fs::copy_options::overwrite_existing);
    bool armed = false, fired = false;
    RunContext* self = nullptr;
    RunContext run([&](const ProgressEvent& e) {
      if (fired) return;
      if (!armed) {
        // The uncut carve is done: what follows runs inside the search's trials.
        armed = e.kind == ProgressEvent::Kind::kLine &&
                e.text.rfind("base cut 0.000 mm: carved", 0) == 0;
        if (armed && inject == Inject::kFileGone) {
          fs::remove(copy);
          fired = true;
        }
        return;
      }
      fired = true;
      if (inject == Inject::kIo) throw Error(ErrorCode::kIo, "cannot write: disk full");
      if (inject == Inject::kInternal) throw Error(ErrorCode::kInternal, "broken invariant");
      self->requestCancel(SIGINT);
    });
    self = &run;
    PrepareResult model;
    CarveResult result;
    try {
      searchBaseCut(copy.string(), l.po, l.co, l.bs, &model, &result, run);
      ADD_FAILURE() << "the search swallowed the error " << int(inject);
    } catch (const Error& e) {
      const ErrorCode want = inject == Inject::kIo         ? ErrorCode::kIo
                             : inject == Inject::kInternal ? ErrorCode::kInternal
                             : inject == Inject::kCancel   ? ErrorCode::kCancelled
                                                           : ErrorCode::kBadInput;
      EXPECT_EQ(e.code(), want) << int(inject) << ": " << e.what();
    }
    EXPECT_TRUE(fired) << "the error was never injected: " << int(inject);
  }
}

}  // namespace
}  // namespace sfcarve
