// The stand pipeline end to end on leaning models: it stands after carving, measured on the
// written mesh, which is closed, 2-manifold and passes the independent verifier.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <gnu/libc-version.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sfcarve/geometry/body.h"
#include "sfcarve/carve/carve.h"
#include "sfcarve/core/error.h"
#include "sfcarve/core/huge_pages.h"
#include "sfcarve/lattice/integrals.h"
#include "sfcarve/io/mesh_io.h"
#include "sfcarve/goals/objective.h"
#include "sfcarve/goals/stand.h"
#include "sfcarve/carve/report.h"
#include "sfcarve/lattice/support.h"
#include "sfcarve/geometry/topology.h"
#include "sfcarve/check/verify.h"
#include "test_cli.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {
namespace fs = std::filesystem;

fs::path work() {
  // One directory per test: ctest runs the tests of this file in parallel processes.
  const fs::path d = fs::temp_directory_path() / "sfcarve_carve_test" /
                     ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::create_directories(d);
  return d;
}

// A leaning parallelepiped: base [0,20]^2 at z = 0, top shifted by `shift` mm in x at height h.
fs::path writeLean(const std::string& name, double shift, double h) {
  const fs::path p = work() / (name + ".obj");
  testing::writeLeaningBlockObj(p, shift, h);
  return p;
}

struct Carved {
  PrepareResult model;
  CarveResult result;
};

Carved carveFile(const fs::path& p, double cell, double min_margin_mm = 1.0) {
  PrepareOptions po;
  po.lattice.cell_mm = cell;
  Carved c;
  c.model = prepare(p.string(), po);
  CarveOptions co;
  StandGoal::Options so;
  so.min_margin_mm = min_margin_mm;
  co.goal = std::make_shared<StandGoal>(so);
  c.result = carve(c.model, co);
  return c;
}

// The checks every carve output gets.
void checkPrintableAndStanding(const Carved& c, const std::string& what) {
  const CarveResult& r = c.result;
  EXPECT_TRUE(isSupportFree(r.structure)) << what;
  // Input does not stand; the result does, measured on the mesh that is written.
  const ContactRegion cr = contactRegion(c.model.outer);
  EXPECT_LT(signedMargin(cr.hull, c.model.body.centreOfMass().head<2>()), 0) << what;
  const Moments measured = meshMoments(r.mesh);
  EXPECT_GT(signedMargin(cr.hull, measured.centreOfMass().head<2>()), 0) << what;
  // The written mesh is closed and 2-manifold, also after the float32 rounding of STL.
  const fs::path stl = work() / (what + ".stl");
  writeMesh(stl.string(), r.mesh);
  const MeshReadResult back = readMesh(stl.string());
  EXPECT_TRUE(back.topology.closed()) << what << ": " << back.topology.boundary_edges << " boundary, "
                                      << back.topology.nonmanifold_edges << " non-manifold edges";
  EXPECT_TRUE(back.topology.oriented()) << what;
  EXPECT_EQ(back.topology.voidShells(), r.voids.shells) << what;
  // Predicted vs measured centre of mass (bound: docs/results.md).
  EXPECT_LT((measured.centreOfMass() - r.predicted.centreOfMass()).norm(), 0.05) << what;
  // The reported result figure is that of the returned structure, recomputed here: by hand
  // from its moments (stand energy = 0.5 distance^2) and by objectives.h's energy(body, s).
  const Moments carved = c.model.body - voidMoments(r.structure);
  const double d = (carved.centreOfMass().head<2>() - r.target).norm();
  EXPECT_NEAR(r.dithered.distance_mm, d, 1e-9) << what;
  EXPECT_NEAR((r.dithered.com - carved.centreOfMass()).norm(), 0.0, 1e-9) << what;
  EXPECT_NEAR(r.dithered.energy, 0.5 * d * d, 1e-9 * (1 + d * d)) << what;
  const StandObjective spec(r.target);
  EXPECT_NEAR(energy(c.model.body, r.structure, spec), r.dithered.energy, 1e-9 * (1 + d * d)) << what;
  EXPECT_NEAR((r.predicted.centreOfMass() - carved.centreOfMass()).norm(), 0.0, 1e-9) << what;
  // It is no worse than the naive assignment or any iteration's dithered structure, and the
  // mesh that is written agrees with it (within the com bound above).
  EXPECT_LE(r.dithered.energy, r.naive.energy) << what;
  for (const auto& it : r.iterations) EXPECT_LE(r.dithered.energy, it.dithered.energy) << what;
  EXPECT_NEAR((measured.centreOfMass().head<2>() - r.target).norm(), d, 0.05) << what;
  // The independent slicer-style checker agrees: no islands or overhangs over voids, stands.
  VerifyOptions vo;
  vo.stand = true;
  const VerifyReport vr = verifyMesh(back.mesh, vo);
  EXPECT_TRUE(vr.passed()) << what << ":\n" << vr.summary();
}

TEST(Carve, LeaningBlockStandsAfterCarving) {
  // This 20 mm block at cell 2 reaches +0.52 mm, short of the default 1 mm margin
  // (StandGoal::min_margin_mm): the goal is checked at 0.25 mm here.
  const Carved c = carveFile(writeLean("lean", 22, 50), 2.0, 0.25);
  ASSERT_GT(c.model.lattice.grid->size(), 500u);
  EXPECT_TRUE(c.result.goal_reached);
  EXPECT_GT(c.result.margin_mm, 0);
  EXPECT_LT(c.result.idealized.distance_mm, c.result.input.distance_mm);
  ASSERT_FALSE(c.result.iterations.empty());
  checkPrintableAndStanding(c, "lean");
}

// Every shipped sample that cannot stand solid stands after carving (default options).
class CarveSample : public ::testing::TestWithParam<std::string> {};

TEST_P(CarveSample, StandsAfterCarving) {
  const fs::path p = fs::path(SFCARVE_SOURCE_DIR) / "vdb_samples" / (GetParam() + ".obj");
  ASSERT_TRUE(fs::exists(p)) << p;
  const Carved c = carveFile(p, 0.0);
  EXPECT_TRUE(c.result.goal_reached) << GetParam();
  EXPECT_GT(c.model.lattice.grid->size(), 10000u) << "default cell size should give tens of thousands of cells";
  checkPrintableAndStanding(c, GetParam());
  ASSERT_GT(c.result.voids.carved_cells, 0u);
  EXPECT_LE(c.result.voids.max_deviation_samples, 0.5) << GetParam();
  // Output size stays practical for slicers: at most 24 void triangles per carved cell.
  EXPECT_LE(double(c.result.voids.triangles) / double(c.result.voids.carved_cells), 24.0)
      << GetParam();
}

// The ellipsoid is the spin sample, but it does not stand solid either (margin -2.38 mm).
INSTANTIATE_TEST_SUITE_P(Samples, CarveSample, ::testing::Values("tower", "spheres", "ellipsoid"));

TEST(Carve, SameInputSameOutputBytes) {
  const fs::path p = writeLean("lean_det", 24, 50);
  const Carved a = carveFile(p, 3.0), b = carveFile(p, 3.0);
  EXPECT_EQ(a.result.mesh.vertices, b.result.mesh.vertices);
  EXPECT_EQ(a.result.mesh.triangles, b.result.mesh.triangles);
  EXPECT_EQ(carveReportJson(a.model, {}, a.result, "x", false), carveReportJson(b.model, {}, b.result, "x", false));
  const VerifyReport vr = verifyMesh(a.result.mesh, VerifyOptions{});
  EXPECT_TRUE(vr.passed()) << vr.summary();
}

// Runs f and expects it to throw Error kBadOptions naming `option`; returns the message ("" and
// a failure when nothing is thrown).
std::string expectBadOption(const std::function<void()>& f, const std::string& option) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kBadOptions);
    EXPECT_EQ(e.option(), option);
    return e.what();
  }
  ADD_FAILURE() << "expected an error";
  return "";
}

// A wall thicker than half a cell is refused, naming the option field (not a CLI flag).
TEST(Carve, TminThickerThanHalfACellIsABadOption) {
  PrepareOptions po;
  po.lattice.cell_mm = 3.0;
  const PrepareResult model = prepare(writeLean("thick", 10, 30).string(), po);
  CarveOptions co;
  co.t_min_mm = 2.0;
  const std::string what = expectBadOption([&] { carve(model, co); }, "CarveOptions::t_min_mm");
  EXPECT_EQ(what.find("--"), std::string::npos) << what;
}

// A model prepared without the surface level set (ShellOptions::keep_surface = false) carves
// for the solid mass model as with it; the print model, which reads the surface, is refused.
TEST(Carve, WithoutTheSurfaceSameSolidCarveAndThePrintModelIsRefused) {
  PrepareOptions po;
  po.lattice.cell_mm = 3.0;
  const std::string path = writeLean("nosurface", 10, 30).string();
  const PrepareResult keep = prepare(path, po);
  po.shell.keep_surface = false;
  const PrepareResult drop = prepare(path, po);
  ASSERT_NE(keep.shell.surface, nullptr);
  EXPECT_EQ(drop.shell.surface, nullptr);
  ASSERT_EQ(drop.lattice.grid->size(), keep.lattice.grid->size());
  CarveOptions co;
  co.voids.samples_per_cell = 4;
  const CarveResult a = carve(keep, co), b = carve(drop, co);
  EXPECT_EQ(a.structure.off, b.structure.off);
  EXPECT_EQ(a.mesh.vertices, b.mesh.vertices);
  co.print.infill_fraction = 0.2;
  const std::string what = expectBadOption([&] { carve(drop, co); }, "");
  EXPECT_NE(what.find("keep_surface"), std::string::npos) << what;
}

// CLI: exit 3 with a clear message for a model that cannot stand, best result still written;
// bad options fail before any work.
int runCli(const std::string& args, std::string* err, const std::string& env = "") {
  const fs::path e = work() / "stderr.txt";
  const std::string cmd = env + std::string(SFCARVE_BINARY_DIR) + "/bin/sfcarve " + args + " >/dev/null 2>" + e.string();
  const int st = std::system(cmd.c_str());
  std::ifstream f(e);
  std::stringstream ss;
  ss << f.rdbuf();
  *err = ss.str();
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(CarveCli, UnbalanceableModelExitsThreeAndWritesBest) {
  const fs::path p = writeLean("toofar", 90, 40);
  const fs::path out = work() / "toofar_out";
  fs::remove_all(out);
  std::string err;
  EXPECT_EQ(runCli("carve " + p.string() + " --goal stand --cell 3 -o " + out.string(), &err), 3) << err;
  EXPECT_NE(err.find("cannot be balanced by carving alone"), std::string::npos) << err;
  EXPECT_NE(err.find("margin"), std::string::npos) << err;
  ASSERT_TRUE(fs::exists(out / "toofar.stl"));
  // The best result is still printable (it just does not stand).
  const MeshReadResult best = readMesh((out / "toofar.stl").string());
  EXPECT_TRUE(best.topology.closed() && best.topology.oriented());
  const VerifyReport vr = verifyMesh(best.mesh, VerifyOptions{});
  EXPECT_TRUE(vr.passed()) << vr.summary();
  EXPECT_TRUE(fs::exists(out / "toofar.vdb"));
  EXPECT_TRUE(fs::exists(out / "toofar.json"));
}

std::string fileBytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Thread count does not change the result: the written mesh and grids are the same bytes at
// 1 and 2 threads (Ceres, TBB fills, refinement scoring and void meshing are all deterministic).
TEST(CarveCli, OneAndTwoThreadsWriteTheSameBytes) {
  const fs::path p = writeLean("threads", 22, 50);
  std::string err;
  for (int t : {1, 2}) {
    const fs::path out = work() / ("threads_" + std::to_string(t));
    fs::remove_all(out);
    // --min-margin 0.25: this lean reaches +0.52 mm; the test is about bytes, not the goal.
    ASSERT_EQ(runCli("carve " + p.string() + " --cell 2 --min-margin 0.25 --threads " + std::to_string(t) + " -o " +
                         out.string(), &err), 0) << err;
  }
  // And without malloc's huge pages (huge_pages.h): the same bytes; the report says which.
  const fs::path small = work() / "threads_small_pages";
  fs::remove_all(small);
  ASSERT_EQ(runCli("carve " + p.string() + " --cell 2 --min-margin 0.25 --threads 2 -o " + small.string(),
                   &err, "SFCARVE_HUGE_PAGES=0 "), 0) << err;
  for (const char* ext : {".stl", ".vdb"}) {
    const std::string a = fileBytes(work() / "threads_1" / (std::string("threads") + ext));
    const std::string b = fileBytes(work() / "threads_2" / (std::string("threads") + ext));
    EXPECT_FALSE(a.empty()) << ext;
    EXPECT_TRUE(a == b) << ext << " differs between 1 and 2 threads";
    EXPECT_TRUE(a == fileBytes(small / (std::string("threads") + ext))) << ext << " differs without huge pages";
  }
  // What the CLI should have chosen here, from the same inputs it reads.
  std::string thp;
  std::ifstream thp_file("/sys/kernel/mm/transparent_hugepage/enabled");
  std::getline(thp_file, thp);
  const char* tun = std::getenv("GLIBC_TUNABLES");
  const bool preset = tun && std::string(tun).find("glibc.malloc.hugetlb=1") != std::string::npos;
#if defined(__SANITIZE_ADDRESS__)
  const bool reexec = false;  // AddressSanitizer's allocator: no re-exec (huge_pages.h)
#else
  const bool reexec = !hugePagesTunables(tun, thp, std::getenv("SFCARVE_HUGE_PAGES"),
                                         gnu_get_libc_version(), std::getenv("LD_PRELOAD"))
                           .empty();
#endif
  const auto flag = [&](const fs::path& dir) {
    const std::string j = fileBytes(dir / "threads.json");
    if (j.find("\"malloc_huge_pages\": true") != std::string::npos) return 1;
    return j.find("\"malloc_huge_pages\": false") != std::string::npos ? 0 : -1;
  };
  EXPECT_EQ(flag(work() / "threads_1"), preset || reexec ? 1 : 0) << thp;
  EXPECT_EQ(flag(small), preset ? 1 : 0);
}

TEST(CarveCli, BadOptionsFailBeforeWork) {
  const fs::path p = writeLean("opts", 24, 50);
  const fs::path out = work() / "opts_out";
  for (const std::string bad : {"--cell -1", "--alpha 0", "--alpha 61", "--shell 15", "--tmin -1",
                                "--goal fly", "--target 1", "--format ply"}) {
    fs::remove_all(out);
    std::string err;
    EXPECT_EQ(runCli("carve " + p.string() + " " + bad + " -o " + out.string(), &err), 2) << bad;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << bad << ": " << err;
    EXPECT_FALSE(fs::exists(out / "opts.stl")) << bad;
  }
  // The CLI names its own flags in a library error (cli_run.h: cliMessage).
  std::string err;
  EXPECT_EQ(runCli("carve " + p.string() + " --cell 3 --tmin 2 -o " + out.string(), &err), 2);
  EXPECT_NE(err.find("--tmin is thicker than half a cell: use a larger --cell"), std::string::npos)
      << err;
  // Fields checked by the library's IsValid: the message names the flag, not the C++ field.
  for (const std::string bad : {"--min-margin -1", "--max-base-cut -1", "--samples-per-cell 50",
                                "--adaptivity 2"}) {
    EXPECT_EQ(runCli("carve " + p.string() + " " + bad + " -o " + out.string(), &err), 2) << bad;
    EXPECT_NE(err.find("sfcarve: error: " + bad.substr(0, bad.find(' ')) + " must be"),
              std::string::npos) << bad << ": " << err;
    EXPECT_EQ(err.find("::"), std::string::npos) << bad << ": " << err;
  }
}

// True for a line glog writes: a severity letter, the date as MMDD (or YYYYMMDD, glog 0.6's
// default) and a space ("E20261223 14:40:19.507606 12053 file.cc:95] ..."), or its "Logging
// before InitGoogleLogging()" warning.
bool isGlogLine(const std::string& line) {
  if (line.find("Logging before InitGoogleLogging") != std::string::npos) return true;
  if (line.empty() || std::string("WEIF").find(line[0]) == std::string::npos) return false;
  size_t digits = 0;
  while (1 + digits < line.size() && std::isdigit(static_cast<unsigned char>(line[1 + digits])))
    ++digits;
  return (digits == 4 || digits == 8) && 1 + digits < line.size() && line[1 + digits] == ' ';
}

// The ellipsoid sample at 3 mm cells makes Ceres stop on invalid steps in the second solve
// (glog's "E... trust_region_minimizer.cc:95] Terminating: ..." and "Logging before
// InitGoogleLogging()" when not silenced, shown by --verbose): no glog line reaches stderr, and
// the report and the summary say in our words that the solver stopped early.
TEST(CarveCli, NoSolverLogLinesOnStderrAndTheEarlyStopIsReported) {
  const fs::path out = work() / "out";
  fs::remove_all(out);
  const std::string args = "carve " SFCARVE_SOURCE_DIR "/vdb_samples/ellipsoid.obj --cell 3 -o " +
                           out.string();
  const testing::CliRun quiet = testing::runSfcarve(args, work());
  EXPECT_EQ(quiet.code, 3) << quiet.err;  // this lattice is too coarse to balance it
  std::istringstream lines(quiet.err);
  for (std::string line; std::getline(lines, line);)
    EXPECT_FALSE(isGlogLine(line)) << "a glog line on stderr: " << line;
  EXPECT_EQ(quiet.err.find("trust_region"), std::string::npos) << quiet.err;
  EXPECT_NE(quiet.out.find("solver         iteration 2 stopped early: no step lowered the cost"),
            std::string::npos) << quiet.out;
  const nlohmann::json j = nlohmann::json::parse(testing::slurpFile(out / "ellipsoid.json"));
  size_t stopped = 0;
  for (const auto& it : j.at("iterations"))
    if (!it.at("solver_stopped_early").is_null()) {
      ++stopped;
      EXPECT_NE(it["solver_stopped_early"].get<std::string>().find("invalid steps"),
                std::string::npos);
    }
  EXPECT_EQ(stopped, 1u);
  // The premise: this run does make Ceres log (shown with --verbose).
  const testing::CliRun verbose = testing::runSfcarve(args + " --verbose", work());
  EXPECT_NE(verbose.err.find("trust_region_minimizer.cc"), std::string::npos) << verbose.err;
  bool glog = false;
  std::istringstream vlines(verbose.err);
  for (std::string line; std::getline(vlines, line);) glog = glog || isGlogLine(line);
  EXPECT_TRUE(glog) << verbose.err;
}

// ---- spin and yo-yo ---------------------------------------------------------------------------

nlohmann::json readJson(const fs::path& p) {
  std::ifstream f(p);
  return nlohmann::json::parse(f);
}

struct SpinCase {
  const char* name;
  const char* carve_args;   // goal and axis
  const char* verify_args;  // axis
};
void PrintTo(const SpinCase& c, std::ostream* os) { *os << c.name << " " << c.carve_args; }

// Every shipped spin / yo-yo sample misses the goal solid, reaches it after carving (exit 0),
// and `sfcarve verify --spin` on the written mesh finds: axis within 1 deg, com within 0.1 mm
// of the axis, E_spin lower than the solid's, closed, oriented, no islands or overhang over
// voids. The carve report's figures agree with verify's independent ones.
class CarveSpinSample : public ::testing::TestWithParam<SpinCase> {};

TEST_P(CarveSpinSample, SpinsAfterCarvingAndPassesVerify) {
  const SpinCase k = GetParam();
  const fs::path in = fs::path(SFCARVE_SOURCE_DIR) / "vdb_samples" / (std::string(k.name) + ".obj");
  ASSERT_TRUE(fs::exists(in)) << in;
  const fs::path out = work() / k.name;
  fs::remove_all(out);
  std::string err;
  ASSERT_EQ(runCli("carve " + in.string() + " " + k.carve_args + " --threads 2 -o " + out.string(), &err), 0)
      << err;
  const fs::path stl = out / (std::string(k.name) + ".stl");
  ASSERT_TRUE(fs::exists(stl));
  const fs::path vj = out / "verify.json", sj = out / "solid.json";
  EXPECT_EQ(runCli("verify " + stl.string() + " --spin " + k.verify_args +
                       " --spin-tol-deg 1 --spin-tol-mm 0.1 --json " + vj.string(), &err), 0)
      << err;
  ASSERT_EQ(runCli("verify " + in.string() + " --spin " + k.verify_args + " --json " + sj.string(), &err), 0)
      << err;
  const nlohmann::json v = readJson(vj), solid = readJson(sj), rep = readJson(out / (std::string(k.name) + ".json"));
  // The solid misses the goal; the carved mesh reaches it.
  EXPECT_TRUE(solid["spin"]["axis_angle_deg"].get<double>() > 1.0 ||
              solid["spin"]["com_offset_mm"].get<double>() > 0.1);
  EXPECT_TRUE(v["passed"].get<bool>()) << v["failures"];
  EXPECT_LE(v["spin"]["axis_angle_deg"].get<double>(), 1.0);
  EXPECT_LE(v["spin"]["com_offset_mm"].get<double>(), 0.1);
  EXPECT_LT(v["spin"]["e_spin"].get<double>(), solid["spin"]["e_spin"].get<double>());
  EXPECT_TRUE(v["topology"]["closed"].get<bool>());
  EXPECT_TRUE(v["topology"]["oriented"].get<bool>());
  EXPECT_GT(v["topology"]["void_shells"].get<int>(), 0) << "no voids were carved";
  // The report agrees with verify: input = the solid, measured_on_mesh = the written mesh.
  const nlohmann::json& s = rep["spin"];
  EXPECT_TRUE(s["goal_reached"].get<bool>());
  EXPECT_TRUE(rep["goal_reached"].get<bool>());
  EXPECT_NEAR(s["table3"]["input"]["e_spin"].get<double>(), solid["spin"]["e_spin"].get<double>(), 1e-6);
  EXPECT_NEAR(s["table3"]["input"]["axis_angle_deg"].get<double>(),
              solid["spin"]["axis_angle_deg"].get<double>(), 1e-4);
  EXPECT_NEAR(s["table3"]["input"]["com_offset_mm"].get<double>(),
              solid["spin"]["com_offset_mm"].get<double>(), 1e-4);
  EXPECT_NEAR(s["measured_on_mesh"]["e_spin"].get<double>(), v["spin"]["e_spin"].get<double>(), 1e-5);
  EXPECT_NEAR(s["measured_on_mesh"]["axis_angle_deg"].get<double>(),
              v["spin"]["axis_angle_deg"].get<double>(), 1e-2);
  EXPECT_NEAR(s["measured_on_mesh"]["com_offset_mm"].get<double>(),
              v["spin"]["com_offset_mm"].get<double>(), 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Samples, CarveSpinSample,
                         ::testing::Values(SpinCase{"top_bump", "--goal spin", ""},
                                           SpinCase{"top_tilted", "--goal spin", ""},
                                           SpinCase{"yoyo", "--goal yoyo --axis x", "--axis x"}),
                         [](const ::testing::TestParamInfo<SpinCase>& i) { return std::string(i.param.name); });

// A block with a thin tab far out to one side: the tab is all shell (1 mm thick, nothing to
// carve) and outweighs anything carving the block can move, so the centre of mass stays off
// the spin axis: exit 3, a message naming the figure, the best result written and printable.
fs::path writeTabbedBlock(const std::string& name) {
  // Profile in the xz plane (CCW), extruded over y in [-10, 10].
  const double px[8] = {-10, 10, 10, 70, 70, 10, 10, -10};
  const double pz[8] = {0, 0, 10, 10, 11, 11, 20, 20};
  TriMesh m;
  for (double y : {-10.0, 10.0})
    for (int i = 0; i < 8; ++i) m.vertices.emplace_back(px[i], y, pz[i]);
  const int caps[6][3] = {{0, 1, 2}, {0, 2, 5}, {0, 5, 6}, {0, 6, 7}, {2, 3, 4}, {2, 4, 5}};
  for (const auto& t : caps) {
    m.triangles.push_back({t[0], t[1], t[2]});
    m.triangles.push_back({8 + t[0], 8 + t[2], 8 + t[1]});
  }
  for (int i = 0; i < 8; ++i) {
    const int j = (i + 1) % 8;
    m.triangles.push_back({i, 8 + i, 8 + j});
    m.triangles.push_back({i, 8 + j, j});
  }
  if (meshMoments(m).v < 0)
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
  const fs::path p = work() / (name + ".obj");
  writeMesh(p.string(), m, MeshFormat::kObj);
  return p;
}

TEST(CarveCli, UnspinnableModelExitsThreeAndWritesBest) {
  const fs::path p = writeTabbedBlock("tabbed");
  const MeshReadResult in = readMesh(p.string());
  ASSERT_TRUE(in.topology.closed() && in.topology.oriented());
  const fs::path out = work() / "tabbed_out";
  fs::remove_all(out);
  std::string err;
  EXPECT_EQ(runCli("carve " + p.string() + " --goal spin --cell 2 -o " + out.string(), &err), 3) << err;
  EXPECT_NE(err.find("cannot be made to spin by carving alone"), std::string::npos) << err;
  EXPECT_NE(err.find("centre of mass"), std::string::npos) << err;
  EXPECT_NE(err.find("missed by"), std::string::npos) << err;
  ASSERT_TRUE(fs::exists(out / "tabbed.stl"));
  EXPECT_TRUE(fs::exists(out / "tabbed.json"));
  const nlohmann::json rep = readJson(out / "tabbed.json");
  EXPECT_FALSE(rep["goal_reached"].get<bool>());
  EXPECT_FALSE(rep["spin"]["goal_message"].get<std::string>().empty());
  EXPECT_GT(rep["spin"]["measured_on_mesh"]["com_offset_mm"].get<double>(), 0.1);
  const MeshReadResult best = readMesh((out / "tabbed.stl").string());
  const VerifyReport vr = verifyMesh(best.mesh, VerifyOptions{});
  EXPECT_TRUE(vr.passed()) << vr.summary();
}

}  // namespace
}  // namespace sfcarve
