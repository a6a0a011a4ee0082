// Dirty models carved as a new user would (the CLI, default options but a coarse cell): every
// run exits 0 or 3 (with a hint), or 2 with a message naming the defect, never 4 or a crash;
// every written mesh is closed and oriented, its outer surface within the size bound
// max(2 x input triangles, 50,000), and the body that was balanced is the union's volume (the
// clean model's, or the column integration of the overlapping copies, test_columns.h).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <cstdio>
#include <random>

#include "sfcarve/geometry/body.h"
#include "sfcarve/geometry/topology.h"
#include "sfcarve/io/mesh_io.h"
#include "test_cli.h"
#include "test_columns.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {
namespace fs = std::filesystem;

fs::path work() {
  const fs::path d = fs::temp_directory_path() / "sfcarve_dirty_models_test" /
                     ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::create_directories(d);
  return d;
}

struct Dirty {
  std::string name;
  TriMesh mesh;
  double volume = 0.0;  // of the printed solid, from the clean model(s)
};

std::vector<Dirty> dirtyModels() {
  const TriMesh tower =
      readMesh(std::string(SFCARVE_SOURCE_DIR) + "/vdb_samples/tower.obj").mesh;
  const double v = meshMoments(tower).v;
  std::vector<Dirty> out;
  std::mt19937 rng(9);
  TriMesh m = tower;
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  out.push_back({"insideout", m, v});
  m = tower;
  for (auto& t : m.triangles)
    if (rng() % 10 < 3) std::swap(t[1], t[2]);
  out.push_back({"flipped30", m, v});
  m = tower;
  m.triangles.insert(m.triangles.end(), tower.triangles.begin(), tower.triangles.end());
  out.push_back({"duplicate", m, v});
  m = tower;
  m.triangles.erase(std::remove_if(m.triangles.begin(), m.triangles.end(),
                                   [&](const auto&) { return rng() % 20 == 0; }),
                    m.triangles.end());
  out.push_back({"holes5", m, v});
  m = tower;
  {
    const auto t = tower.triangles[tower.triangles.size() / 3];
    const Eigen::Vector3d mid = 0.5 * (tower.vertices[size_t(t[0])] + tower.vertices[size_t(t[1])]);
    m.vertices.push_back(mid + Eigen::Vector3d(0, 0, 4));
    m.triangles.push_back({t[0], t[1], int32_t(m.vertices.size() - 1)});
    m.triangles.push_back({t[1], t[0], int32_t(m.vertices.size() - 1)});
  }
  out.push_back({"fin", m, v});
  {
    TriMesh two = tower;
    for (auto& p : two.vertices) p += Eigen::Vector3d(7.0, 1.0, 0.0);
    m = tower;
    m.append(two);
    out.push_back({"overlap", m, testing::columnUnion({&tower, &two}, 0.1).volume});
  }
  {
    const TriMesh blob = testing::makeLumpyBlob(4, 0.6);
    Eigen::Vector3d lo, hi;
    blob.bounds(&lo, &hi);
    m = testing::withScanDefects(
        blob, [&](const Eigen::Vector3d& p) { return p.z() < lo.z() + 1.0 && p.x() > 3; }, 200,
        40, 3);
    out.push_back({"scanlike", m, meshMoments(blob).v});
  }
  return out;
}

TEST(DirtyModels, CarveToClosedMeshesOfTheUnionWithinTheSizeBound) {
  const fs::path d = work();
  for (const Dirty& m : dirtyModels()) {
    const fs::path in = d / (m.name + ".obj"), out = d / m.name;
    testing::writeObjFile(in, m.mesh);
    const testing::CliRun r =
        testing::runSfcarve("carve " + in.string() + " --goal stand --cell 2.5 -o " + out.string(), d);
    ASSERT_TRUE(r.code == 0 || r.code == 3) << m.name << ": exit " << r.code << "\n" << r.err;
    if (r.code == 3) {
      EXPECT_NE(r.err.find("base cut"), std::string::npos) << m.name << r.err;
    }
    EXPECT_TRUE(r.err.find("repair:") != std::string::npos ||
                r.err.find("inside out") != std::string::npos) << m.name << ": " << r.err;
    const MeshReadResult written = readMesh((out / (m.name + ".stl")).string());
    EXPECT_TRUE(written.topology.closed() && written.topology.oriented()) << m.name;
    std::ifstream f(out / (m.name + ".json"));
    const nlohmann::json j = nlohmann::json::parse(f);
    EXPECT_NEAR(j.at("body_volume_mm3").get<double>(), m.volume, 0.005 * m.volume) << m.name;
    const size_t bound = std::max<size_t>(2 * m.mesh.triangles.size(), 50000);
    EXPECT_LE(j.at("repair").at("outer_triangles").get<size_t>(), bound) << m.name;
    EXPECT_EQ(j.at("repair").at("level_set_parts").get<size_t>(), 0u) << m.name;
    std::printf("%-10s exit %d | triangles in %zu, outer %zu (bound %zu) | body %.1f mm^3, "
                "reference %.1f (%+.3f %%) | margin %.3f mm\n",
                m.name.c_str(), r.code, m.mesh.triangles.size(),
                j.at("repair").at("outer_triangles").get<size_t>(), bound,
                j.at("body_volume_mm3").get<double>(), m.volume,
                100.0 * (j.at("body_volume_mm3").get<double>() / m.volume - 1.0),
                j.at("support_margin_mm").get<double>());
    // The written mesh holds the outer surface and the voids: outer minus voids.
    EXPECT_NEAR(meshMoments(written.mesh).v,
                j.at("body_volume_mm3").get<double>() - j.at("void_volume_mm3").get<double>(),
                1e-3 * m.volume) << m.name;
  }
}

TEST(DirtyModels, WhatCannotBeRepairedIsExitTwoNamingTheDefect) {
  const fs::path d = work();
  // A flat sheet bounds nothing.
  TriMesh sheet;
  sheet.vertices = {{0, 0, 0}, {30, 0, 0}, {30, 30, 0}, {0, 30, 0}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  testing::writeObjFile(d / "sheet.obj", sheet);
  const testing::CliRun r =
      testing::runSfcarve("carve " + (d / "sheet.obj").string() + " --goal stand -o " +
                              (d / "sheet").string(), d);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.err.find("too small"), std::string::npos) << r.err;
  EXPECT_TRUE(r.err.find("encloses no volume") != std::string::npos ||
              r.err.find("zero volume") != std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "sheet" / "sheet.stl"));
}

}  // namespace
}  // namespace sfcarve
