// "Never crash, never run away" (docs/reliability.md): truncated inputs of every format exit 2
// with a one-line message and write nothing; absurd sizes are refused with the estimate and a
// value that fits; SIGINT / SIGTERM stop a carve with 130 / 143 and leave no partial file;
// the strict STL / PLY readers; .vdb inputs honour --up / --units; fuzz regression inputs.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <openvdb/openvdb.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sfcarve/core/error.h"
#include "sfcarve/carve/carve.h"
#include "sfcarve/check/gcode.h"
#include "sfcarve/check/verify.h"
#include "sfcarve/core/run_context.h"
#include "sfcarve/goals/stand.h"
#include "sfcarve/lattice/integrals.h"
#include "sfcarve/optimize/solve.h"
#include "sfcarve/model/estimate.h"
#include "sfcarve/io/mesh_io.h"
#include "sfcarve/io/mesh_readers.h"
#include "sfcarve/model/prepare.h"
#include "sfcarve/io/vdb_io.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {
namespace fs = std::filesystem;

const std::string kCli = SFCARVE_BINARY_DIR "/bin/sfcarve";

fs::path work() {
  const fs::path d = fs::temp_directory_path() / "sfcarve_reliability" /
                     ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

void spit(const fs::path& p, const std::string& b) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(b.data(), std::streamsize(b.size()));
}

struct Child {
  pid_t pid = -1;
  fs::path err_path;
};

// Starts the CLI with `args`, stdout/stderr to files in `dir`; progress lines on stderr when
// `progress`.
Child spawn(const std::vector<std::string>& args, const fs::path& dir, bool progress = false) {
  Child c;
  c.err_path = dir / "stderr";
  const fs::path out = dir / "stdout";
  // Removed before the fork: waitForProgress must never see an earlier run's stderr in the
  // time between the fork and the child's O_TRUNC.
  std::error_code ec;
  fs::remove(c.err_path, ec);
  c.pid = ::fork();
  if (c.pid == 0) {
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(c.err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(o, 1);
    ::dup2(e, 2);
    ::setenv("SFCARVE_PROGRESS", progress ? "1" : "0", 1);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(kCli.c_str()));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(kCli.c_str(), argv.data());
    ::_exit(127);
  }
  return c;
}

struct Outcome {
  bool exited = false;
  int code = -1;    // exit code when exited
  int signal = 0;   // terminating signal otherwise
  std::string err;  // stderr
};

Outcome wait(const Child& c) {
  int st = 0;
  ::waitpid(c.pid, &st, 0);
  Outcome o;
  o.exited = WIFEXITED(st);
  o.code = o.exited ? WEXITSTATUS(st) : -1;
  o.signal = WIFSIGNALED(st) ? WTERMSIG(st) : 0;
  o.err = slurp(c.err_path);
  return o;
}

Outcome runCli(const std::vector<std::string>& args, const fs::path& dir) {
  return wait(spawn(args, dir));
}

int lines(const std::string& s) {
  int n = 0;
  for (char ch : s) n += ch == '\n';
  return n;
}

// Regular files in `dir` (recursively), excluding the child's stdout / stderr captures.
std::vector<std::string> filesIn(const fs::path& dir) {
  std::vector<std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(e.path().filename().string());
  return out;
}

// A level-set sphere (world mm, band +-1.5 voxels), set voxel by voxel.
openvdb::FloatGrid::Ptr sphereLevelSet(float r, const openvdb::Vec3f& c, float voxel) {
  openvdb::initialize();
  auto g = openvdb::FloatGrid::create(1.5f * voxel);
  g->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
  g->setGridClass(openvdb::GRID_LEVEL_SET);
  g->setName("surface");
  auto acc = g->getAccessor();
  const int n = int(std::ceil((r + 2 * voxel) / voxel));
  const openvdb::Vec3f ci = c / voxel;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) {
        const openvdb::Coord q(int(std::round(ci.x())) + i, int(std::round(ci.y())) + j, int(std::round(ci.z())) + k);
        const float d = (openvdb::Vec3f(float(q.x()), float(q.y()), float(q.z())) * voxel - c).length() - r;
        if (std::abs(d) < 1.5f * voxel) acc.setValue(q, d);
      }
  openvdb::tools::signedFloodFill(g->tree());
  return g;
}

// ---- sample files in every format ----------------------------------------------------------

std::string objText(const TriMesh& m) {
  std::ostringstream o;
  o.precision(9);
  for (const auto& v : m.vertices) o << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : m.triangles) o << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  return o.str();
}

std::string offText(const TriMesh& m) {
  std::ostringstream o;
  o.precision(9);
  o << "OFF\n" << m.vertices.size() << " " << m.triangles.size() << " 0\n";
  for (const auto& v : m.vertices) o << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : m.triangles) o << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  return o.str();
}

std::string stlAscii(const TriMesh& m) {
  std::ostringstream o;
  o.precision(9);
  o << "solid s\n";
  for (const auto& t : m.triangles) {
    o << "facet normal 0 0 0\nouter loop\n";
    for (int k = 0; k < 3; ++k) {
      const auto& v = m.vertices[size_t(t[size_t(k)])];
      o << "vertex " << v.x() << " " << v.y() << " " << v.z() << "\n";
    }
    o << "endloop\nendfacet\n";
  }
  return o.str() + "endsolid s\n";
}

std::string plyHeader(const TriMesh& m, const char* fmt) {
  std::ostringstream o;
  o << "ply\nformat " << fmt << " 1.0\nelement vertex " << m.vertices.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nelement face " << m.triangles.size()
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  return o.str();
}

std::string plyAscii(const TriMesh& m) {
  std::ostringstream o;
  o.precision(9);
  o << plyHeader(m, "ascii");
  for (const auto& v : m.vertices) o << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : m.triangles) o << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  return o.str();
}

std::string plyBinary(const TriMesh& m, bool big_endian) {
  std::string o = plyHeader(m, big_endian ? "binary_big_endian" : "binary_little_endian");
  auto put = [&](const void* p, size_t n) {
    const char* c = static_cast<const char*>(p);
    for (size_t i = 0; i < n; ++i) o.push_back(c[big_endian ? n - 1 - i : i]);
  };
  for (const auto& v : m.vertices)
    for (int k = 0; k < 3; ++k) {
      const float f = float(v[k]);
      put(&f, 4);
    }
  for (const auto& t : m.triangles) {
    o.push_back(3);
    for (int k = 0; k < 3; ++k) put(&t[size_t(k)], 4);
  }
  return o;
}

struct Sample {
  std::string name;  // file name with extension
  std::string bytes;
  bool text;  // cut points are moved into the middle of a token
};

std::vector<Sample> samples(const fs::path& d, const TriMesh& m) {
  std::vector<Sample> s;
  s.push_back({"m.obj", objText(m), true});
  s.push_back({"ascii.stl", stlAscii(m), true});
  writeMesh((d / "bin.stl").string(), m);
  s.push_back({"bin.stl", slurp(d / "bin.stl"), false});
  s.push_back({"ascii.ply", plyAscii(m), true});
  s.push_back({"le.ply", plyBinary(m, false), false});
  s.push_back({"be.ply", plyBinary(m, true), false});
  s.push_back({"m.off", offText(m), true});
  writeMesh((d / "m.3mf").string(), m, MeshFormat::k3mf);
  s.push_back({"m.3mf", slurp(d / "m.3mf"), false});
  writeVdb((d / "m.vdb").string(), {sphereLevelSet(10.0f, openvdb::Vec3f(0, 0, 10), 0.5f)},
           openvdb::MetaMap());
  s.push_back({"m.vdb", slurp(d / "m.vdb"), false});
  for (const char* f : {"bin.stl", "m.3mf", "m.vdb"}) fs::remove(d / f);
  return s;
}

// ---- the readers ---------------------------------------------------------------------------

TEST(StrictReaders, EveryEncodingReadsTheSameMesh) {
  const fs::path d = work();
  const TriMesh m = testing::makeIcosphere(10, 2, {0, 0, 10});
  for (const auto& s : samples(d, m)) {
    if (s.name == "m.vdb") continue;
    spit(d / s.name, s.bytes);
    const MeshReadResult r = readMesh((d / s.name).string());
    EXPECT_EQ(r.mesh.vertices.size(), m.vertices.size()) << s.name;
    EXPECT_EQ(r.mesh.triangles.size(), m.triangles.size()) << s.name;
    EXPECT_TRUE(r.topology.closed() && r.topology.oriented()) << s.name;
    EXPECT_TRUE(r.warnings.empty()) << s.name;
  }
}

TEST(StrictReaders, DeclaredCountsAreCheckedAgainstTheFile) {
  const TriMesh m = testing::makeBox({0, 0, 0}, {10, 10, 10});
  std::string ply = plyBinary(m, false);
  const size_t at = ply.find("element vertex 8");
  ply.replace(at, 16, "element vertex 4000000000");
  EXPECT_THROW(parsePly("x.ply", ply), Error);
  std::string stl(84, '\0');
  stl[80] = char(0xff);
  stl[81] = char(0xff);
  stl[82] = char(0xff);
  stl[83] = char(0x7f);  // 2^31 triangles in 84 bytes
  try {
    parseStl("x.stl", stl);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kBadInput);
    EXPECT_NE(std::string(e.what()).find("declares"), std::string::npos) << e.what();
  }
  std::string bad_index = plyAscii(m);
  bad_index.replace(bad_index.rfind("3 "), 2, "3 9");  // vertex 9x of 8
  EXPECT_THROW(parsePly("x.ply", bad_index), Error);
  EXPECT_THROW(parseStl("x.stl", "solid x\nfacet normal 0 0 0\nouter loop\nvertex 0 0 nan\n"), Error);
}

TEST(Reliability, TruncatedFileOfEveryFormatExitsTwoAndWritesNothing) {
  const fs::path d = work();
  const TriMesh m = testing::makeIcosphere(10, 2, {0, 0, 10});
  for (const auto& s : samples(d, m)) {
    for (double frac : {0.05, 0.3, 0.55, 0.8, 0.97}) {
      size_t cut = size_t(frac * double(s.bytes.size()));
      if (s.text) {  // inside a token: "1.2|34", never at a line end
        while (cut + 1 < s.bytes.size() && (std::isspace(static_cast<unsigned char>(s.bytes[cut - 1])) ||
                                            std::isspace(static_cast<unsigned char>(s.bytes[cut]))))
          ++cut;
      }
      const fs::path in = d / ("cut_" + std::to_string(cut) + "_" + s.name);
      spit(in, s.bytes.substr(0, cut));
      const fs::path out = d / ("out_" + std::to_string(cut) + "_" + s.name);
      const Outcome o = runCli({"carve", in.string(), "-o", out.string(), "--cell", "2"}, d);
      const std::string what = s.name + " cut at " + std::to_string(cut) + " of " + std::to_string(s.bytes.size());
      ASSERT_TRUE(o.exited) << what << ": killed by signal " << o.signal;
      if (s.name == "m.obj" && o.code != 2) {
        // OBJ declares no counts: a cut inside the face list can leave a valid open mesh,
        // which is carved through the level set with a warning.
        EXPECT_TRUE(o.code == 0 || o.code == 3) << what << ": " << o.err;
        EXPECT_NE(o.err.find("warning"), std::string::npos) << what;
        continue;
      }
      EXPECT_EQ(o.code, 2) << what << ": " << o.err;
      EXPECT_EQ(lines(o.err), 1) << what << ": " << o.err;
      EXPECT_EQ(o.err.rfind("sfcarve: error:", 0), 0u) << what << ": " << o.err;
      EXPECT_TRUE(filesIn(out).empty()) << what;
    }
  }
}

// ---- estimates -----------------------------------------------------------------------------

TEST(Reliability, AbsurdCellIsRefusedWithTheEstimateAndAValueThatFits) {
  const fs::path d = work();
  writeMesh((d / "box.stl").string(), testing::makeBox({0, 0, 0}, {200, 200, 200}));
  const fs::path out = d / "out";
  Outcome o = runCli({"carve", (d / "box.stl").string(), "--cell", "0.02", "-o", out.string()}, d);
  ASSERT_TRUE(o.exited);
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_EQ(lines(o.err), 1) << o.err;
  EXPECT_NE(o.err.find("--cell 0.02 gives ~"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("cells (> --max-cells 4e+06); --cell "), std::string::npos) << o.err;
  EXPECT_NE(o.err.find(" fits"), std::string::npos) << o.err;
  EXPECT_TRUE(filesIn(out).empty());

  // The suggested value passes the check (a small limit keeps the run short).
  o = runCli({"voxelize", (d / "box.stl").string(), "--cell", "1", "--max-cells", "2000", "-o",
              (d / "v.vdb").string()}, d);
  EXPECT_EQ(o.code, 2) << o.err;
  const size_t at = o.err.find("; --cell ");
  ASSERT_NE(at, std::string::npos) << o.err;
  const std::string fit = o.err.substr(at + 9, o.err.find(' ', at + 9) - at - 9);
  o = runCli({"voxelize", (d / "box.stl").string(), "--cell", fit, "--max-cells", "2000", "-o",
              (d / "v.vdb").string()}, d);
  EXPECT_EQ(o.code, 0) << "--cell " << fit << ": " << o.err;

  o = runCli({"voxelize", (d / "box.stl").string(), "--voxel", "0.001", "-o", (d / "w.vdb").string()}, d);
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_NE(o.err.find("--voxel 0.001 gives ~"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("--max-voxels"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(d / "w.vdb"));
}

TEST(Reliability, EstimateScalesWithTheCellAndVoxelSize) {
  const TriMesh box = testing::makeBox({0, 0, 0}, {100, 100, 100});
  const WorkEstimate a = estimateWork(box, 1e6, 2.0, 30, 0.4, 0.5);
  const WorkEstimate b = estimateWork(box, 1e6, 1.0, 30, 0.4, 0.5);
  EXPECT_NEAR(b.cells / a.cells, 8.0, 1e-9);  // cells ~ 1 / edge^3
  EXPECT_GT(a.cells, 1e6 / 8.0 * 0.1);
  const WorkEstimate c = estimateWork(box, 1e6, 2.0, 30, 0.2, 0.5);
  EXPECT_GT(c.voxels, 4 * a.voxels);  // a band of the same mm holds >= 4x the voxels
  EXPECT_GT(c.bytes, a.bytes);
}

// Vertex positions of an OBJ written by sfcarve.
std::vector<Eigen::Vector3d> objVertices(const fs::path& p) {
  std::vector<Eigen::Vector3d> v;
  std::istringstream in(slurp(p));
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("v ", 0) != 0) continue;
    std::istringstream l(line.substr(2));
    Eigen::Vector3d x;
    l >> x.x() >> x.y() >> x.z();
    v.push_back(x);
  }
  return v;
}

openvdb::FloatGrid::Ptr vdbGrid(const fs::path& p, const std::string& name) {
  openvdb::initialize();
  openvdb::io::File f(p.string());
  f.open();
  auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(f.readGrid(name));
  f.close();
  return g;
}

// A model at 1e8 mm carves like the same model at the origin (it is carved in a recentred
// frame); every output is in the input's frame. The box corners are exact in float32 (STL).
TEST(Reliability, FarFromTheOriginCarvesLikeAtTheOrigin) {
  const fs::path d = work();
  const double X = 1e8;
  writeMesh((d / "near.stl").string(), testing::makeBox({0, 0, 0}, {32, 32, 32}));
  writeMesh((d / "far.stl").string(), testing::makeBox({X, 0, 0}, {X + 32, 32, 32}));
  const std::vector<std::string> common = {"--format", "obj", "--cell", "3", "--threads", "1"};
  auto run = [&](const std::string& name, const std::string& target) {
    std::vector<std::string> a = {"carve", (d / (name + ".stl")).string(), "-o",
                                  (d / name).string(), "--target", target};
    a.insert(a.end(), common.begin(), common.end());
    return runCli(a, d);
  };
  const Outcome near = run("near", "12,16");
  const Outcome far = run("far", "100000012,16");  // --target is in the input frame
  ASSERT_TRUE(near.exited && far.exited);
  ASSERT_TRUE(near.code == 0 || near.code == 3) << near.err;
  EXPECT_EQ(far.code, near.code) << far.err;

  const auto jn = nlohmann::json::parse(slurp(d / "near" / "near.json"));
  const auto jf = nlohmann::json::parse(slurp(d / "far" / "far.json"));
  EXPECT_FALSE(jn.contains("recentred_by_mm"));
  ASSERT_TRUE(jf.contains("recentred_by_mm"));
  EXPECT_EQ(jf["recentred_by_mm"], nlohmann::json::array({X, 0.0, 0.0}));
  EXPECT_EQ(jf["lattice"]["cells"], jn["lattice"]["cells"]);
  EXPECT_GT(jn["lattice"]["cells"].get<double>(), 100);
  const double vn = jn["void_volume_mm3"], vf = jf["void_volume_mm3"];
  EXPECT_GT(vn, 0.0);
  EXPECT_NEAR(vf, vn, 1e-9 * vn);
  EXPECT_EQ(jf["mesh"]["triangles"], jn["mesh"]["triangles"]);
  EXPECT_EQ(jf["mesh"]["cavities"], jn["mesh"]["cavities"]);
  EXPECT_EQ(jf["support_margin_mm"], jn["support_margin_mm"]);
  // World-frame figures shifted by exactly the offset (double resolution at 1e8: 1.5e-8 mm).
  const Eigen::Vector3d shift(X, 0, 0);
  auto expectShifted = [&](const nlohmann::json& a, const nlohmann::json& b, const char* what) {
    ASSERT_EQ(a.size(), b.size()) << what;
    for (size_t i = 0; i < a.size(); ++i)
      EXPECT_NEAR(b[i].get<double>() - shift[int(i)], a[i].get<double>(), 1e-7) << what << i;
  };
  expectShifted(jn["predicted"]["com_mm"], jf["predicted"]["com_mm"], "predicted com ");
  expectShifted(jn["measured_on_mesh"]["com_mm"], jf["measured_on_mesh"]["com_mm"], "mesh com ");
  expectShifted(jn["target_mm"], jf["target_mm"], "target ");
  expectShifted(jn["contact"]["centroid_mm"], jf["contact"]["centroid_mm"], "contact ");
  EXPECT_EQ(jf["target_mm"][0].get<double>(), X + 12);
  EXPECT_EQ(jf["contact"]["ground_z_mm"], jn["contact"]["ground_z_mm"]);

  // The mesh: the same vertices, shifted by the offset (OBJ keeps every double at 1e8 mm).
  const auto mn = objVertices(d / "near" / "near.obj"), mf = objVertices(d / "far" / "far.obj");
  ASSERT_EQ(mn.size(), mf.size());
  ASSERT_FALSE(mn.empty());
  double dev = 0;
  for (size_t i = 0; i < mn.size(); ++i) dev = std::max(dev, (mf[i] - shift - mn[i]).norm());
  EXPECT_LT(dev, 1e-6);

  // The grids: the same voxels and values; index -> world shifted by the offset.
  for (const char* name : {"cells", "shell"}) {
    const auto gn = vdbGrid(d / "near" / "near.vdb", name);
    const auto gf = vdbGrid(d / "far" / "far.vdb", name);
    ASSERT_TRUE(gn && gf) << name;
    EXPECT_EQ(gf->activeVoxelCount(), gn->activeVoxelCount()) << name;
    size_t differ = 0;
    auto af = gf->getConstAccessor();
    for (auto it = gn->cbeginValueOn(); it; ++it)
      if (!af.isValueOn(it.getCoord()) || af.getValue(it.getCoord()) != *it) ++differ;
    EXPECT_EQ(differ, 0u) << name;
    const openvdb::Vec3d ijk(3, -2, 5);
    const openvdb::Vec3d wn = gn->indexToWorld(ijk), wf = gf->indexToWorld(ijk);
    EXPECT_NEAR(wf.x() - X, wn.x(), 1e-7) << name;
    EXPECT_NEAR(wf.y(), wn.y(), 1e-12) << name;
    EXPECT_NEAR(wf.z(), wn.z(), 1e-12) << name;
  }
}

// Binary STL is float32: 8 mm steps at 1e8 mm. The carve still runs; the warning says so.
TEST(Reliability, FarFromTheOriginWarnsThatStlCannotHoldIt) {
  const fs::path d = work();
  writeMesh((d / "far.stl").string(), testing::makeBox({1e8, 0, 0}, {1e8 + 32, 32, 32}));
  const Outcome o = runCli({"carve", (d / "far.stl").string(), "-o", (d / "out").string(),
                            "--cell", "4", "--threads", "1"}, d);
  ASSERT_TRUE(o.exited);
  EXPECT_TRUE(o.code == 0 || o.code == 3) << o.err;
  EXPECT_NE(o.err.find("warning: the model lies"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("--format obj"), std::string::npos) << o.err;
  EXPECT_TRUE(fs::exists(d / "out" / "far.stl"));
}

// A model near the origin is not recentred, whatever its size: its outputs stay as they were.
TEST(Reliability, RecentringLeavesModelsNearTheOriginAlone) {
  const Eigen::Vector3d lo(-50, 100, 0), hi(150, 300, 80);
  EXPECT_TRUE(recentringOrigin(lo, hi, 0.1).isZero());  // 300 mm < 16384 voxels
  const Eigen::Vector3d far = recentringOrigin(lo + Eigen::Vector3d(3e7, 0, 0),
                                               hi + Eigen::Vector3d(3e7, 0, 0), 0.1);
  EXPECT_EQ(far, Eigen::Vector3d(3e7, 0, 0));  // the extent's power of ten (1000 mm) rounds
  // An axis whose centre is near 0 is left alone even when another is far.
  EXPECT_EQ(recentringOrigin({-5, -5, 1e6}, {5, 5, 1e6 + 10}, 0.1), Eigen::Vector3d(0, 0, 1e6));
}

// ---- signals -------------------------------------------------------------------------------

// Waits until the child printed a progress line (or `limit` passed).
void waitForProgress(const Child& c, std::chrono::milliseconds limit) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < limit) {
    if (slurp(c.err_path).find("sfcarve: ") != std::string::npos) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

void expectInterrupted(int sig, int expected_code) {
  const fs::path d = work();
  const fs::path out = d / "out";
  const Child c = spawn({"carve", SFCARVE_SOURCE_DIR "/vdb_samples/tower.obj", "--goal", "stand",
                         "-o", out.string()}, d, true);
  waitForProgress(c, std::chrono::milliseconds(1000));
  ::kill(c.pid, sig);
  const Outcome o = wait(c);
  ASSERT_TRUE(o.exited) << "killed by signal " << o.signal << ": " << o.err;
  EXPECT_EQ(o.code, expected_code) << o.err;
  EXPECT_NE(o.err.find("interrupted"), std::string::npos) << o.err;
  EXPECT_TRUE(filesIn(out).empty()) << filesIn(out).front();
}

TEST(Reliability, SigintStopsACarveWith130AndNoFile) { expectInterrupted(SIGINT, 130); }
TEST(Reliability, SigtermStopsACarveWith143AndNoFile) { expectInterrupted(SIGTERM, 143); }

TEST(Reliability, AnInterruptedRunNeverReplacesACompletedOutput) {
  const fs::path d = work();
  const fs::path out = d / "out";
  fs::create_directories(d / "small");
  fs::create_directories(d / "big");
  writeMesh((d / "small" / "m.stl").string(), testing::makeIcosphere(10, 2, {0, 0, 10}));
  Outcome o = runCli({"carve", (d / "small" / "m.stl").string(), "--cell", "3", "-o", out.string()}, d);
  ASSERT_TRUE(o.code == 0 || o.code == 3) << o.err;
  const std::string before = slurp(out / "m.stl");
  ASSERT_FALSE(before.empty());
  fs::copy_file(SFCARVE_SOURCE_DIR "/vdb_samples/tower.obj", d / "big" / "m.obj");
  const Child c = spawn({"carve", (d / "big" / "m.obj").string(), "-o", out.string()}, d, true);
  waitForProgress(c, std::chrono::milliseconds(1000));
  ::kill(c.pid, SIGINT);
  o = wait(c);
  EXPECT_EQ(o.code, 130) << o.err;
  EXPECT_EQ(slurp(out / "m.stl"), before);
  for (const auto& f : filesIn(out)) EXPECT_EQ(f.find(".tmp"), std::string::npos) << f;
  for (const auto& f : filesIn(out)) EXPECT_EQ(f.find(".partial"), std::string::npos) << f;
}

// A cancelled run stops every long stage with CancelledError: prepare, the shell alone
// (meshToVolume through the OpenVDB interrupter), the lattice, the solve (Ceres through its
// iteration callback, and the low-rank solver), dithering, refining, the void meshing, the whole
// carve, the verifier and the G-code reader. The same calls with a fresh context run through.
TEST(Cancel, EveryLongStageStopsWithCancelledError) {
  RunContext run;
  run.requestCancel(SIGTERM);
  const std::string tower = SFCARVE_SOURCE_DIR "/vdb_samples/tower.obj";
  PrepareOptions po;
  po.lattice.cell_mm = 3.0;
  try {
    prepare(tower, po, run);
    ADD_FAILURE() << "prepare ran to the end";
  } catch (const CancelledError& e) {
    EXPECT_EQ(e.signal(), SIGTERM);
  }
  const PrepareResult model = prepare(tower, po);
  const TriMesh box = testing::makeBox({0, 0, 0}, {20, 20, 20});
  ShellOptions so;
  so.voxel_mm = 0.5;
  EXPECT_THROW(buildShell(box, true, so, run), CancelledError);
  EXPECT_NO_THROW(buildShell(box, true, so));
  LatticeOptions lo = po.lattice;
  EXPECT_THROW(classifyCells(*model.shell.interior, lo, run), CancelledError);

  SolveInput in;
  in.body = model.body;
  in.grid = model.lattice.grid;
  SolveOptions sopt;
  sopt.objective = std::make_shared<StandObjective>(Eigen::Vector2d(5, 0));
  for (SolveMethod method : {SolveMethod::kCeres, SolveMethod::kLowRank}) {
    sopt.method = method;
    EXPECT_THROW(solveContinuous(in, sopt, run), CancelledError) << int(method);
  }
  const SolveResult sr = solveContinuous(in, sopt);
  DitherOptions dopt;
  dopt.tau_min = 0.05;
  EXPECT_THROW(dither(in.grid, sr.tau, dopt, nullptr, run), CancelledError);
  DitherResult dr = dither(in.grid, sr.tau, dopt);
  RefineOptions ro;
  ro.tau_min = dopt.tau_min;
  Structure s = dr.structure;
  EXPECT_THROW(refine(model.body, *sopt.objective, &s, ro, nullptr, run), CancelledError);
  VoidMeshOptions vo;
  vo.build_grid = false;
  ASSERT_GT(voidMoments(dr.structure).v, 0.0) << "nothing to mesh";
  EXPECT_THROW(meshVoids(dr.structure, vo, run), CancelledError);
  EXPECT_THROW(carve(model, CarveOptions(), run), CancelledError);
  VerifyOptions vopt;
  EXPECT_THROW(verifyMesh(model.outer, vopt, run), CancelledError);
  EXPECT_NO_THROW(verifyMesh(model.outer, vopt));
  std::string gcode = "G21\nG90\nM82\nG1 Z0.2 F600\n";
  for (int i = 1; i <= 5000; ++i)
    gcode += "G1 X" + std::to_string(i % 10) + " Y1 E" + std::to_string(i) + "\n";
  EXPECT_THROW(analyzeGcode(gcode, GcodeOptions(), "test", run), CancelledError);
  EXPECT_NO_THROW(analyzeGcode(gcode, GcodeOptions(), "test"));
}

// ---- .vdb inputs ---------------------------------------------------------------------------

TEST(Reliability, VdbInputHonoursUpUnitsAndScale) {
  const fs::path d = work();
  // A level-set sphere of radius 3 (file units) centred at y = 5.
  writeVdb((d / "s.vdb").string(), {sphereLevelSet(3.0f, openvdb::Vec3f(0, 5, 0), 0.1f)},
           openvdb::MetaMap());
  PrepareOptions o;
  o.read.up = "y";
  o.read.units = "cm";
  o.read.scale = 2.0;
  o.shell.shell_mm = 1.0;
  o.lattice.cell_mm = 10.0;
  const PrepareResult r = prepare((d / "s.vdb").string(), o);
  Eigen::Vector3d lo, hi;
  ASSERT_TRUE(r.outer.bounds(&lo, &hi));
  // Up y: file y becomes world z; cm and scale 2: x20. Centre z = 100 mm, radius 60 mm.
  EXPECT_NEAR(0.5 * (lo.z() + hi.z()), 100.0, 2.0);
  EXPECT_NEAR(hi.x() - lo.x(), 120.0, 4.0);
  EXPECT_NEAR(0.5 * (lo.y() + hi.y()), 0.0, 2.0);
}

// ---- fuzz regressions ----------------------------------------------------------------------

TEST(Reliability, FuzzRegressionInputsGiveErrorsNotCrashes) {
  const fs::path dir = SFCARVE_SOURCE_DIR "/tests/data/fuzz";
  ASSERT_TRUE(fs::is_directory(dir));
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (ext == ".md") continue;
    ++n;
    try {
      if (ext == ".vdb") readLevelSet(e.path().string());
      else readMesh(e.path().string());
    } catch (const Error&) {
      // expected
    }
  }
  EXPECT_GT(n, 0);
}

}  // namespace
}  // namespace sfcarve
