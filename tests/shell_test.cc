// The shell stage (shell.h) on an axis-aligned box, where everything is known by hand: the
// signed distance of the surface, the eroded interior (the box shrunk by shell_mm on every
// side), its volume, and the errors for a shell thicker than the model and for bad options.
#include <gtest/gtest.h>
#include <openvdb/tools/Interpolation.h>

#include <cmath>

#include "sfcarve/geometry/body.h"
#include "sfcarve/core/error.h"
#include "sfcarve/model/shell.h"
#include "sfcarve/geometry/topology.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {

// Box [0.1, 10.1] x [0.1, 8.1] x [0.1, 6.1]: with 0.25 mm voxels (centres at multiples of
// 0.25) and a 1 mm shell every face of the eroded box lies midway between voxel centres.
const Eigen::Vector3d kLo(0.1, 0.1, 0.1), kHi(10.1, 8.1, 6.1);
constexpr double kVoxel = 0.25, kShell = 1.0;

ShellResult boxShell(double shell_mm = kShell) {
  ShellOptions o;
  o.voxel_mm = kVoxel;
  o.shell_mm = shell_mm;
  return buildShell(testing::makeBox(kLo, kHi), true, o);
}

double sample(const openvdb::FloatGrid& g, const Eigen::Vector3d& p) {
  return openvdb::tools::BoxSampler::sample(g.tree(), g.worldToIndex(openvdb::Vec3d(p.x(), p.y(), p.z())));
}

TEST(Shell, SurfaceDistanceSignsAndValues) {
  const ShellResult r = boxShell();
  ASSERT_TRUE(r.surface && r.interior);
  EXPECT_EQ(r.voxel_mm, kVoxel);
  EXPECT_EQ(r.surface->getGridClass(), openvdb::GRID_LEVEL_SET);
  EXPECT_EQ(r.interior->getName(), "shell");
  // Near a face (away from edges) the distance is the distance to that face: negative inside,
  // positive outside. Trilinear interpolation of an exact linear field is exact up to float
  // rounding; allow a tenth of a voxel.
  const double tol = 0.1 * kVoxel;
  EXPECT_NEAR(sample(*r.surface, {0.6, 4.1, 3.1}), -0.5, tol);   // 0.5 inside the x = 0.1 face
  EXPECT_NEAR(sample(*r.surface, {-0.3, 4.1, 3.1}), 0.4, tol);   // 0.4 outside it
  EXPECT_NEAR(sample(*r.surface, {5.1, 4.1, 5.3}), -0.8, tol);   // 0.8 below the top face
  EXPECT_NEAR(sample(*r.surface, {5.1, 8.4, 3.1}), 0.3, tol);    // 0.3 beyond the y = 8.1 face
  // Deep inside and far outside only the sign is defined (narrow band).
  EXPECT_LT(sample(*r.surface, {5.1, 4.1, 3.1}), 0);
  EXPECT_GT(sample(*r.surface, {20, 4.1, 3.1}), 0);
  // The mesh was closed and oriented: it is used as it is, without warnings.
  EXPECT_FALSE(r.outer_rebuilt);
  EXPECT_EQ(r.outer.vertices.size(), 8u);
  EXPECT_TRUE(r.warnings.empty());
}

// Where the interior changes sign walking from `inside` towards `outside` (in steps of
// 1/100 voxel), world mm along the segment.
double zeroCrossing(const openvdb::FloatGrid& g, const Eigen::Vector3d& inside,
                    const Eigen::Vector3d& outside) {
  const double len = (outside - inside).norm();
  const int n = int(std::ceil(len / (0.01 * kVoxel)));
  for (int i = 1; i <= n; ++i) {
    const Eigen::Vector3d p = inside + (outside - inside) * (double(i) / n);
    if (sample(g, p) >= 0) return (p - inside).norm();
  }
  return len;
}

TEST(Shell, InteriorIsTheBoxErodedByTheShellWithinAVoxel) {
  const ShellResult r = boxShell();
  const Eigen::Vector3d c = 0.5 * (kLo + kHi);  // (5.1, 4.1, 3.1)
  EXPECT_LT(sample(*r.interior, c), 0);
  // Along each axis from the centre the interior ends kShell inside the face.
  for (int a = 0; a < 3; ++a) {
    for (int side : {-1, 1}) {
      Eigen::Vector3d out = c;
      out[a] = side < 0 ? kLo[a] - 0.5 : kHi[a] + 0.5;
      const double face = side < 0 ? c[a] - kLo[a] : kHi[a] - c[a];
      EXPECT_NEAR(zeroCrossing(*r.interior, c, out), face - kShell, kVoxel)
          << "axis " << a << " side " << side;
    }
  }
  // Inside the shell (0.5 mm below the surface) is not interior; 1.5 mm below is.
  EXPECT_GT(sample(*r.interior, {0.6, 4.1, 3.1}), 0);
  EXPECT_LT(sample(*r.interior, {1.6, 4.1, 3.1}), 0);
  // Voxel estimate of the volume: the eroded box is 8 x 6 x 4 mm and its faces lie at least
  // 0.1 mm from the nearest voxel centres, so counting centres is exact here.
  EXPECT_NEAR(r.interior_volume_mm3, 8.0 * 6.0 * 4.0, 1e-9);
}

TEST(Shell, ZeroShellKeepsTheSurface) {
  ShellOptions o;
  o.shell_mm = 0.0;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;  // shell.h: shell_mm >= 0
  const ShellResult r = boxShell(0.0);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.6, 4.1, 3.1), Eigen::Vector3d(5.1, 4.1, 5.3)})
    EXPECT_EQ(sample(*r.interior, p), sample(*r.surface, p));
  EXPECT_NEAR(r.interior_volume_mm3, 10.0 * 8.0 * 6.0, 1e-9);
}

TEST(Shell, WithoutTheSurfaceTheInteriorIsTheSame) {
  const ShellResult keep = boxShell();
  ShellOptions o;
  o.voxel_mm = kVoxel;
  o.shell_mm = kShell;
  o.keep_surface = false;
  const ShellResult drop = buildShell(testing::makeBox(kLo, kHi), true, o);
  EXPECT_EQ(drop.surface, nullptr);
  ASSERT_NE(keep.surface, nullptr);
  ASSERT_NE(drop.interior, nullptr);
  EXPECT_EQ(drop.interior->getName(), "shell");
  EXPECT_EQ(drop.interior->background(), keep.interior->background());
  EXPECT_EQ(drop.interior->activeVoxelCount(), keep.interior->activeVoxelCount());
  EXPECT_EQ(drop.interior_volume_mm3, keep.interior_volume_mm3);
  // Every value, active or not, tiles included, equals the kept-surface build's.
  size_t n = 0;
  openvdb::FloatGrid::ConstAccessor acc = keep.interior->getConstAccessor();
  for (auto it = drop.interior->cbeginValueAll(); it; ++it, ++n) {
    ASSERT_EQ(*it, acc.getValue(it.getCoord())) << it.getCoord();
    ASSERT_EQ(it.isValueOn(), acc.isValueOn(it.getCoord())) << it.getCoord();
  }
  EXPECT_GT(n, 1000u);
}

TEST(Shell, ShellThickerThanTheModelLeavesNothingToCarve) {
  // The box is 6 mm thick: a 3.5 mm shell leaves nothing.
  try {
    boxShell(3.5);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNothingToCarve);
    EXPECT_EQ(exitCode(e), kExitBadInput);
    EXPECT_EQ(e.option(), "ShellOptions::shell_mm");
    EXPECT_NE(std::string(e.what()).find("thicker than the model"), std::string::npos) << e.what();
  }
  // 2.75 mm leaves a 0.5 mm slab (z in [2.85, 3.35]): two layers of voxel centres.
  EXPECT_NEAR(boxShell(2.75).interior_volume_mm3, 4.5 * 2.5 * 0.5, 1e-9);
}

TEST(Shell, InvalidOptionsAreRefused) {
  std::string why;
  for (double v : {-1.0, std::nan("")}) {
    ShellOptions o;
    o.voxel_mm = v;
    EXPECT_FALSE(o.IsValid(&why)) << v;
    EXPECT_NE(why.find("voxel_mm"), std::string::npos) << why;
    o = ShellOptions{};
    o.shell_mm = v;
    EXPECT_FALSE(o.IsValid(&why)) << v;
    EXPECT_NE(why.find("shell_mm"), std::string::npos) << why;
    EXPECT_EQ(why.find("--"), std::string::npos) << "library messages name no CLI flag: " << why;
    o = ShellOptions{};
    o.reach_mm = v;
    EXPECT_FALSE(o.IsValid(&why)) << v;
    EXPECT_THROW(buildShell(testing::makeBox(kLo, kHi), true, o), Error);
  }
  EXPECT_THROW(buildShell(TriMesh{}, true, ShellOptions{}), Error);
}

TEST(Shell, AutoVoxelSize) {
  // A fifth of a cell, bounded by [L/1000, L/150] of the largest side L, two digits.
  const Eigen::Vector3d size(100, 50, 20);
  EXPECT_DOUBLE_EQ(autoVoxelSize(size, 2.0), 0.4);    // 2/5
  EXPECT_DOUBLE_EQ(autoVoxelSize(size, 0.0), 0.5);    // no cell: L/200
  EXPECT_DOUBLE_EQ(autoVoxelSize(size, 200.0), 0.67);  // capped at L/150 = 0.666...
  EXPECT_DOUBLE_EQ(autoVoxelSize(size, 0.01), 0.1);   // at least L/1000
}

TEST(Shell, FillHolesClosesABoxWithoutChangingItsVolume) {
  TriMesh m = testing::makeBox(kLo, kHi);
  m.triangles.pop_back();  // a triangular hole in the last face
  ASSERT_FALSE(analyzeTopology(m).closed());
  const TriMesh filled = fillHoles(m);
  EXPECT_TRUE(analyzeTopology(filled).closed());
  EXPECT_TRUE(analyzeTopology(filled).oriented());
  // The fan lies in the plane of the missing triangle: the volume is the box's again.
  EXPECT_NEAR(meshMoments(filled).v, 10.0 * 8.0 * 6.0, 1e-9);
  // An open mesh whose filled holes close it keeps the input's own triangles (plus the fan),
  // with a warning; it is not rebuilt from the level set.
  ShellOptions o;
  o.voxel_mm = kVoxel;
  o.shell_mm = kShell;
  const ShellResult r = buildShell(m, false, o);
  EXPECT_FALSE(r.outer_rebuilt);
  EXPECT_TRUE(r.holes_filled);
  EXPECT_EQ(r.outer.triangles.size(), m.triangles.size() + 3);  // one fan of 3 triangles
  EXPECT_TRUE(analyzeTopology(r.outer).closed());
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NEAR(r.interior_volume_mm3, 8.0 * 6.0 * 4.0, 1e-9);
}

}  // namespace
}  // namespace sfcarve
