// Lattice geometry facts of docs/method.md section 2, body integrals of simple solids, the run
// context (cancel, progress, temporary files) and the huge-pages decision.
#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "sfcarve/geometry/body.h"
#include "sfcarve/core/huge_pages.h"
#include "sfcarve/lattice/lattice_geometry.h"
#include "sfcarve/core/atomic_file.h"
#include "sfcarve/core/error.h"
#include "sfcarve/core/run_context.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {

double deg(double rad) { return rad * 180.0 / M_PI; }

TEST(LatticeGeometry, FacesAreThirtyDegreesFromVertical) {
  const auto g = LatticeGeometry::make(3.0, 30.0);
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d n = g.A.col((a + 1) % 3).cross(g.A.col((a + 2) % 3)).normalized();
    // A face's angle from vertical equals the angle of its normal from horizontal.
    const double from_vertical = deg(std::asin(std::abs(n.z())));
    EXPECT_NEAR(from_vertical, 30.0, 1e-9) << "face " << a;
  }
}

TEST(LatticeGeometry, EdgesRise4089DegreesAndHaveTheGivenLength) {
  const auto g = LatticeGeometry::make(3.0, 30.0);
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d a = g.A.col(k);
    EXPECT_NEAR(a.norm(), 3.0, 1e-12);
    EXPECT_GT(a.z(), 0.0);  // every basis vector points upward
    EXPECT_NEAR(deg(std::asin(a.z() / a.norm())), 40.89, 0.005);
  }
}

TEST(LatticeGeometry, DeltaDetAndHeight) {
  const double l = 2.5;
  const auto g = LatticeGeometry::make(l, 30.0);
  EXPECT_NEAR(g.s, std::sqrt(1.5), 1e-12);
  EXPECT_NEAR(l / g.h, 1.0801, 1e-4);
  EXPECT_NEAR(g.det(), g.s * g.h * g.h * g.h, 1e-12);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(g.faceDistance(a) / l, 0.98198, 1e-5);
  EXPECT_NEAR(g.cellHeight() / g.h, 2.1213, 1e-4);
  // Round trip world <-> lattice.
  const Eigen::Vector3d u(0.3, -2.0, 5.5);
  EXPECT_LT((g.toLattice(g.toWorld(u)) - u).norm(), 1e-12);
}

TEST(LatticeGeometry, OtherAnglesKeepFacesAtAlpha) {
  for (double alpha : {15.0, 45.0, 60.0}) {
    const auto g = LatticeGeometry::make(1.0, alpha);
    const Eigen::Vector3d n = g.A.col(1).cross(g.A.col(2)).normalized();
    EXPECT_NEAR(deg(std::asin(std::abs(n.z()))), alpha, 1e-9);
  }
}

TEST(Body, BoxMomentsMatchAnalytic) {
  const Eigen::Vector3d lo(1, 2, 3), hi(4, 7, 5);
  const Moments m = meshMoments(testing::makeBox(lo, hi));
  const Eigen::Vector3d d = hi - lo;
  const double v = d.prod();
  EXPECT_NEAR(m.v, v, 1e-9);
  EXPECT_LT((m.centreOfMass() - 0.5 * (lo + hi)).norm(), 1e-12);
  const Eigen::Matrix3d I = m.inertia();
  EXPECT_NEAR(I(0, 0), v * (d.y() * d.y() + d.z() * d.z()) / 12, 1e-9);
  EXPECT_NEAR(I(2, 2), v * (d.x() * d.x() + d.y() * d.y()) / 12, 1e-9);
  EXPECT_NEAR(I(0, 1), 0.0, 1e-9);
}

TEST(Body, SphereMomentsConvergeToAnalytic) {
  const double r = 10;
  double prev_err = 1e9;
  for (int sub = 2; sub <= 5; ++sub) {
    const Moments m = meshMoments(testing::makeIcosphere(r, sub, Eigen::Vector3d(5, 0, 0)));
    const double v = 4.0 / 3.0 * M_PI * r * r * r;
    const double err = std::abs(m.v - v) / v;
    EXPECT_LT(err, prev_err * 0.3) << sub;  // second-order convergence
    prev_err = err;
    EXPECT_NEAR(m.centreOfMass().x(), 5.0, 1e-9);
    const double i_sphere = 0.4 * v * r * r;
    EXPECT_NEAR(m.inertia()(1, 1) / i_sphere, 1.0, 3 * err + 1e-9);
  }
  EXPECT_LT(prev_err, 1e-3);
}

TEST(Body, ContactRegionOfABox) {
  const Moments m = meshMoments(testing::makeBox({0, 0, 0}, {4, 2, 1}));
  const auto cr = contactRegion(testing::makeBox({0, 0, 0}, {4, 2, 1}));
  EXPECT_EQ(cr.hull.size(), 4u);
  EXPECT_NEAR(cr.area_mm2, 8.0, 1e-12);
  EXPECT_NEAR(cr.centroid.x(), 2.0, 1e-12);
  const Eigen::Vector2d c = m.centreOfMass().head<2>();
  EXPECT_NEAR(signedMargin(cr.hull, c), 1.0, 1e-12);
  EXPECT_NEAR(signedMargin(cr.hull, Eigen::Vector2d(6, 1)), -2.0, 1e-12);
}

TEST(WorkProgress, SecondsLeftFollowsTheRateSoFar) {
  WorkProgress p;
  p.done = 3;
  p.total = 8;
  p.seconds = 6.0;
  EXPECT_DOUBLE_EQ(p.secondsLeft(), 10.0);  // 2 s a unit, 5 units left
  p.done = 0;
  EXPECT_TRUE(std::isinf(p.secondsLeft()));
}

TEST(WorkProgress, MeterReportsEachUnitButTheLastToTheSink) {
  std::vector<ProgressEvent> seen;
  const RunContext run([&](const ProgressEvent& e) { seen.push_back(e); }, 0.0);
  {
    WorkMeter m(run, "voids", "colours", 3);
    m.add(1);
    m.add(1);
    m.add(1);  // the last: the stage's end line follows, no progress line
  }
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0].kind, ProgressEvent::Kind::kWork);
  EXPECT_EQ(seen[0].work.stage, "voids");
  EXPECT_EQ(seen[0].work.unit, "colours");
  EXPECT_EQ(seen[0].work.done, 1);
  EXPECT_EQ(seen[1].work.done, 2);
  EXPECT_EQ(seen[1].work.total, 3);
  EXPECT_FALSE(seen[1].work.total_is_bound);
  const RunContext quiet_run;  // no sink: nothing to call
  WorkMeter quiet(quiet_run, "solve", "iterations", 5, true);
  quiet.add(2);
  EXPECT_EQ(seen.size(), 2u);
}

// One sink for the stage lines, the stage times and the work counts, in the order sent.
TEST(RunContext, StageLinesTimesAndWorkReachTheOneSink) {
  std::vector<ProgressEvent> seen;
  RunContext run;
  EXPECT_FALSE(run.reportsProgress());
  run.progress("not seen: no sink yet");
  run.setProgressSink([&](const ProgressEvent& e) { seen.push_back(e); }, 0.0);
  EXPECT_TRUE(run.reportsProgress());
  run.progress("iteration 1: dithering");
  run.stageTime("shell", 2.5);
  WorkMeter m(run, "refine", "passes", 4, true);
  m.add(1);
  ASSERT_EQ(seen.size(), 3u);
  EXPECT_EQ(seen[0].kind, ProgressEvent::Kind::kLine);
  EXPECT_EQ(seen[0].text, "iteration 1: dithering");
  EXPECT_EQ(seen[1].kind, ProgressEvent::Kind::kStage);
  EXPECT_EQ(seen[1].text, "shell");
  EXPECT_DOUBLE_EQ(seen[1].seconds, 2.5);
  EXPECT_EQ(seen[2].kind, ProgressEvent::Kind::kWork);
  EXPECT_TRUE(seen[2].work.total_is_bound);
}

// The first request wins; the error carries its signal, and the exit code is 128 + it.
TEST(RunContext, CancelThrowsCancelledErrorWithTheFirstSignal) {
  RunContext run;
  EXPECT_FALSE(run.cancelRequested());
  EXPECT_NO_THROW(run.throwIfCancelled());
  run.requestCancel(SIGTERM);
  run.requestCancel(SIGINT);
  EXPECT_TRUE(run.cancelRequested());
  EXPECT_EQ(run.cancelSignal(), SIGTERM);
  try {
    run.throwIfCancelled();
    ADD_FAILURE() << "no throw";
  } catch (const CancelledError& e) {
    EXPECT_EQ(e.code(), ErrorCode::kCancelled);
    EXPECT_EQ(e.signal(), SIGTERM);
    EXPECT_EQ(exitCode(e), 143);
    EXPECT_NE(std::string(e.what()).find("SIGTERM"), std::string::npos) << e.what();
  }
  run.resetCancel();
  EXPECT_NO_THROW(run.throwIfCancelled());
  run.requestCancel();  // no signal named: 130, as for SIGINT
  try {
    run.throwIfCancelled();
    ADD_FAILURE() << "no throw";
  } catch (const Error& e) {
    EXPECT_EQ(exitCode(e), 130);
  }
  // Contexts are independent: another one is not cancelled.
  const RunContext other;
  EXPECT_FALSE(other.cancelRequested());
}

// writeAtomically registers its temporary in the run while it writes, and a cancelled run never
// renames it into place (the old file stays, no temporary is left).
TEST(RunContext, AtomicWritesRegisterTheirTemporaryAndACancelKeepsTheOldFile) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "sfcarve_core_test_atomic";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "out.txt").string();
  RunContext run;
  std::vector<std::string> during;
  writeAtomically(path, [&](const std::string& tmp) {
    during = run.temporaries();
    std::ofstream(tmp) << "first";
  }, run);
  ASSERT_EQ(during.size(), 1u);
  EXPECT_EQ(fs::path(during[0]).parent_path(), dir);
  EXPECT_TRUE(run.temporaries().empty());
  run.requestCancel(SIGINT);
  const auto second = [&](const std::string& tmp) { std::ofstream(tmp) << "second"; };
  EXPECT_THROW(writeAtomically(path, second, run), CancelledError);
  std::ifstream f(path);
  std::string text;
  f >> text;
  EXPECT_EQ(text, "first");
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1u) << "a temporary was left";
  {
    const TemporaryFileGuard guard(run, {path + ".partial"});
    EXPECT_EQ(run.temporaries(), std::vector<std::string>{path + ".partial"});
  }
  EXPECT_TRUE(run.temporaries().empty());
  fs::remove_all(dir);
}

// A hard stop removes every registered temporary, and only those.
TEST(RunContext, RemoveTemporaryFilesAndLockRemovesTheRegisteredFiles) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "sfcarve_core_test_remove";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string a = (dir / "a.partial").string(), b = (dir / "b.txt").string();
  std::ofstream(a) << "a";
  std::ofstream(b) << "b";
  // In a child process: the context stays locked for good, as before an _exit.
  EXPECT_EXIT(
      {
        auto* run = new RunContext();  // never destroyed, as the CLI's
        run->addTemporary(a);
        run->removeTemporaryFilesAndLock();
        std::_Exit(fs::exists(a) ? 1 : 0);
      },
      ::testing::ExitedWithCode(0), "");
  EXPECT_FALSE(fs::exists(a));
  EXPECT_TRUE(fs::exists(b));
  fs::remove_all(dir);
}

// The re-exec decision of huge_pages.h: when, and with which GLIBC_TUNABLES.
TEST(HugePages, TunablesOnlyWhenUsefulAndNotSetAlready) {
  const std::string madvise = "always [madvise] never", always = "[always] madvise never";
  EXPECT_EQ(hugePagesTunables(nullptr, madvise, nullptr, "2.36"), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(hugePagesTunables(nullptr, always, nullptr, "2.35"), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(hugePagesTunables("", madvise, nullptr, "2.36"), "glibc.malloc.hugetlb=1");
  // The user's other tunables are kept, and theirs for this one wins (even "=0").
  EXPECT_EQ(hugePagesTunables("glibc.malloc.arena_max=2", madvise, nullptr, "2.36"),
            "glibc.malloc.arena_max=2:glibc.malloc.hugetlb=1");
  EXPECT_EQ(hugePagesTunables("glibc.malloc.hugetlb=0", madvise, nullptr, "2.36"), "");
  // Turned off, huge pages off or unknown, glibc without the tunable.
  EXPECT_EQ(hugePagesTunables(nullptr, madvise, "0", "2.36"), "");
  EXPECT_EQ(hugePagesTunables(nullptr, madvise, "1", "2.36"), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(hugePagesTunables(nullptr, "always madvise [never]", nullptr, "2.36"), "");
  EXPECT_EQ(hugePagesTunables(nullptr, "", nullptr, "2.36"), "");
  EXPECT_EQ(hugePagesTunables(nullptr, madvise, nullptr, "2.34"), "");
  EXPECT_EQ(hugePagesTunables(nullptr, madvise, nullptr, "1.99"), "");
  EXPECT_EQ(hugePagesTunables(nullptr, madvise, nullptr, "3.0"), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(hugePagesTunables(nullptr, madvise, nullptr, "unknown"), "");
  // Another allocator or a tool preloaded (valgrind, heaptrack): left alone.
  EXPECT_EQ(hugePagesTunables(nullptr, madvise, nullptr, "2.36", "libjemalloc.so.2"), "");
  EXPECT_EQ(hugePagesTunables(nullptr, madvise, nullptr, "2.36", ""), "glibc.malloc.hugetlb=1");
}

}  // namespace
}  // namespace sfcarve
