// The float samples (vdb_samples/float_*.obj, found by name): each sinks solid, and after
// `carve --goal float` the written mesh floats upright as `verify --float` measures it, and as
// an independent column integration of the mesh finds (waterline, buoyancy and mass centres
// from vertical rays through the triangles, not the clipping of hydrostatics.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sfcarve/core/mesh.h"
#include "sfcarve/geometry/topology.h"
#include "sfcarve/io/mesh_io.h"
#include "test_cli.h"

namespace sfcarve {
namespace {
namespace fs = std::filesystem;

fs::path work() {
  const fs::path d = fs::path(SFCARVE_BINARY_DIR) / "float_carve_test" /
                     ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::create_directories(d);
  return d;
}

// Columns of pixel `px` mm: per column the z of every crossing of the vertical line through
// its centre with the mesh, sorted. Inside a closed mesh the crossings pair up (in, out).
struct Columns {
  double px = 0.25;
  Eigen::Vector2d origin;
  int nx = 0, ny = 0;
  std::vector<std::vector<double>> z;
};
Columns castColumns(const TriMesh& m, double px) {
  Columns c;
  c.px = px;
  Eigen::Vector3d lo, hi;
  m.bounds(&lo, &hi);
  c.origin = lo.head<2>();
  c.nx = int(std::ceil((hi.x() - lo.x()) / px)) + 1;
  c.ny = int(std::ceil((hi.y() - lo.y()) / px)) + 1;
  c.z.resize(size_t(c.nx) * size_t(c.ny));
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d& a = m.vertices[size_t(t[0])];
    const Eigen::Vector3d& b = m.vertices[size_t(t[1])];
    const Eigen::Vector3d& d = m.vertices[size_t(t[2])];
    const double x0 = std::min({a.x(), b.x(), d.x()}), x1 = std::max({a.x(), b.x(), d.x()});
    const double y0 = std::min({a.y(), b.y(), d.y()}), y1 = std::max({a.y(), b.y(), d.y()});
    const double det = (b.x() - a.x()) * (d.y() - a.y()) - (d.x() - a.x()) * (b.y() - a.y());
    if (det == 0.0) continue;
    for (int i = std::max(0, int((x0 - c.origin.x()) / px) - 1);
         i <= std::min(c.nx - 1, int((x1 - c.origin.x()) / px) + 1); ++i)
      for (int j = std::max(0, int((y0 - c.origin.y()) / px) - 1);
           j <= std::min(c.ny - 1, int((y1 - c.origin.y()) / px) + 1); ++j) {
        // Centres offset by an irrational fraction of a pixel: no ray through an edge.
        const double x = c.origin.x() + (i + 0.5 + 1e-4 * M_SQRT2) * px;
        const double y = c.origin.y() + (j + 0.5 + 1e-4 * M_PI) * px;
        const double u = ((x - a.x()) * (d.y() - a.y()) - (d.x() - a.x()) * (y - a.y())) / det;
        const double v = ((b.x() - a.x()) * (y - a.y()) - (x - a.x()) * (b.y() - a.y())) / det;
        if (u < 0 || v < 0 || u + v > 1) continue;
        c.z[size_t(i) * size_t(c.ny) + size_t(j)].push_back(a.z() + u * (b.z() - a.z()) +
                                                             v * (d.z() - a.z()));
      }
  }
  for (auto& col : c.z) std::sort(col.begin(), col.end());
  return c;
}

// Volume and first moments of the region inside the columns' intervals with z < h.
void integrateBelow(const Columns& c, double h, double* v, Eigen::Vector3d* p) {
  *v = 0.0;
  p->setZero();
  const double area = c.px * c.px;
  for (int i = 0; i < c.nx; ++i)
    for (int j = 0; j < c.ny; ++j) {
      const auto& col = c.z[size_t(i) * size_t(c.ny) + size_t(j)];
      const double x = c.origin.x() + (i + 0.5) * c.px, y = c.origin.y() + (j + 0.5) * c.px;
      for (size_t k = 0; k + 1 < col.size(); k += 2) {
        const double z0 = col[k], z1 = std::min(col[k + 1], h);
        if (z1 <= z0) continue;
        const double len = z1 - z0;
        *v += area * len;
        *p += area * len * Eigen::Vector3d(x, y, 0.5 * (z0 + z1));
      }
    }
}

std::vector<fs::path> floatSamples() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(fs::path(SFCARVE_SOURCE_DIR) / "vdb_samples"))
    if (e.path().extension() == ".obj" && e.path().stem().string().rfind("float_", 0) == 0)
      out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(FloatSamples, EachSinksSolidAndFloatsUprightCarved) {
  const std::vector<fs::path> samples = floatSamples();
  ASSERT_GE(samples.size(), 2u) << "the float samples are vdb_samples/float_*.obj";
  for (const fs::path& in : samples) {
    const std::string name = in.stem().string();
    const fs::path out = work() / name;
    fs::remove_all(out);
    // Solid: it sinks (verify --float fails).
    const testing::CliRun solid = testing::runSfcarve("verify " + in.string() + " --float", work());
    EXPECT_EQ(solid.code, 1) << name << solid.out;
    EXPECT_NE(solid.out.find("sinks"), std::string::npos) << name << solid.out;
    const testing::CliRun c = testing::runSfcarve(
        "carve " + in.string() + " --goal float --threads 2 -o " + out.string(), work());
    ASSERT_EQ(c.code, 0) << name << c.err << c.out;
    const fs::path stl = out / (name + ".stl"), vj = out / "verify.json";
    const testing::CliRun v =
        testing::runSfcarve("verify " + stl.string() + " --float --json " + vj.string(), work());
    EXPECT_EQ(v.code, 0) << name << v.out;
    const nlohmann::json vr = nlohmann::json::parse(testing::slurpFile(vj));
    const nlohmann::json rep = nlohmann::json::parse(testing::slurpFile(out / (name + ".json")));
    EXPECT_TRUE(vr["passed"].get<bool>()) << vr["failures"];
    EXPECT_TRUE(vr["topology"]["closed"].get<bool>());
    EXPECT_GT(vr["topology"]["void_shells"].get<int>(), 0);
    const nlohmann::json& f = vr["float"];
    EXPECT_LE(f["heel_offset_mm"].get<double>(), 0.1);
    EXPECT_GE(f["gm_mm"].get<double>(), f["min_gm_mm"].get<double>());
    EXPECT_TRUE(rep["float"]["goal_reached"].get<bool>());
    // The report's mesh figures are verify's.
    const nlohmann::json& m = rep["float"]["stages"]["mesh"];
    EXPECT_NEAR(m["waterline_z_mm"].get<double>(), f["waterline_z_mm"].get<double>(), 1e-6);
    EXPECT_NEAR(m["gm_mm"].get<double>(), f["gm_mm"].get<double>(), 1e-6);

    // Independently: columns through the written mesh (voids included: the material) and
    // through its outer shells alone (the envelope).
    const MeshReadResult mesh = readMesh(stl.string());
    const MeshTopology topo = analyzeTopology(mesh.mesh);
    TriMesh env;
    env.vertices = mesh.mesh.vertices;
    for (const auto& s : topo.shells)
      if (!s.is_void)
        for (int32_t t : s.triangles) env.triangles.push_back(mesh.mesh.triangles[size_t(t)]);
    const double px = 0.2;
    const Columns all = castColumns(mesh.mesh, px), outer = castColumns(env, px);
    double mv, ev;
    Eigen::Vector3d mp, ep;
    integrateBelow(all, 1e9, &mv, &mp);
    integrateBelow(outer, 1e9, &ev, &ep);
    const double displaced = mv * 1.24 / 1.0;
    ASSERT_LT(displaced, ev) << name << ": it would sink";
    double lo = 0.0, hi = 1e3;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      double bv;
      Eigen::Vector3d bp;
      integrateBelow(outer, mid, &bv, &bp);
      (bv < displaced ? lo : hi) = mid;
    }
    double bv;
    Eigen::Vector3d bp;
    integrateBelow(outer, lo, &bv, &bp);
    const Eigen::Vector3d g = mp / mv, b = bp / bv;
    EXPECT_NEAR(lo, f["waterline_z_mm"].get<double>(), 0.1) << name;
    EXPECT_LT((g.head<2>() - b.head<2>()).norm(), 0.15) << name << ": heeled or trimmed";
    EXPECT_NEAR(g.z(), f["com_mm"][2].get<double>(), 0.05) << name;
    EXPECT_NEAR(b.z(), f["buoyancy_mm"][2].get<double>(), 0.05) << name;
  }
}

}  // namespace
}  // namespace sfcarve
