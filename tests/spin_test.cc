// Spin point, table-3 figures and the goal check (spin.h), on meshes with known answers.
#include "sfcarve/goals/spin.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "sfcarve/geometry/body.h"
#include "sfcarve/core/error.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {

using testing::makeBox;

TriMesh transformed(TriMesh m, const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  for (auto& v : m.vertices) v = r * v + t;
  return m;
}

// An upside-down square pyramid: apex (ax, ay, 0) at the bottom, base square of half side h at
// height z = 10.
TriMesh invertedPyramid(double ax, double ay, double h) {
  TriMesh m;
  m.vertices = {{ax, ay, 0.0},          {ax - h, ay - h, 10.0}, {ax + h, ay - h, 10.0},
                {ax + h, ay + h, 10.0}, {ax - h, ay + h, 10.0}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}, {0, 4, 3}, {0, 1, 4}, {1, 2, 3}, {1, 3, 4}};
  if (meshMoments(m).v < 0)
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

TEST(SpinPoint, PointedBottomSpinsOnItsLowestPoint) {
  const TriMesh m = invertedPyramid(3.0, -2.0, 5.0);
  const ContactRegion c = contactRegion(m);
  ASSERT_TRUE(c.pointed());
  const Eigen::Vector3d p = defaultSpinPoint(m, c, 2);
  EXPECT_NEAR((p - Eigen::Vector3d(3.0, -2.0, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((lowestPoint(m) - Eigen::Vector3d(3.0, -2.0, 0.0)).norm(), 0.0, 1e-12);
}

TEST(SpinPoint, FlatBottomSpinsOnTheContactCentre) {
  // A box [1, 5] x [2, 4] x [0, 3]: the contact region is its bottom, centre (3, 3).
  const TriMesh m = makeBox({1, 2, 0}, {5, 4, 3});
  const ContactRegion c = contactRegion(m);
  ASSERT_FALSE(c.pointed());
  const Eigen::Vector3d p = defaultSpinPoint(m, c, 2);
  EXPECT_NEAR((p - Eigen::Vector3d(3.0, 3.0, 0.0)).norm(), 0.0, 1e-12);
}

TEST(SpinPoint, YoyoSpinsThroughTheBoundingBoxCentre) {
  const TriMesh m = invertedPyramid(3.0, -2.0, 5.0);
  const ContactRegion c = contactRegion(m);
  for (int axis : {0, 1}) {
    const Eigen::Vector3d p = defaultSpinPoint(m, c, axis);
    EXPECT_NEAR((p - Eigen::Vector3d(3.0, -2.0, 5.0)).norm(), 0.0, 1e-12) << axis;
  }
}

// A box a x b x c (a > b > c) has principal moments V/12 (b^2 + c^2) etc.; the largest is
// about the shortest edge. Tilting the box by a known angle about a known axis tilts it.
TEST(SpinFigures, TiltedBoxKnownAngleOffsetAndEnergy) {
  const double a = 40, b = 30, c = 10, tilt_deg = 7.0;
  const TriMesh box = makeBox({-a / 2, -b / 2, -c / 2}, {a / 2, b / 2, c / 2});
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(tilt_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d t(2.0, -1.0, 20.0);
  const Moments m = meshMoments(transformed(box, r, t));
  const Eigen::Vector3d spin_point(0.5, 1.0, 0.0);
  const SpinFigures f = spinFigures(m, spin_point, 2);
  EXPECT_NEAR(f.axis_angle_deg, tilt_deg, 1e-9);
  EXPECT_NEAR(f.com_offset_mm, std::hypot(2.0 - 0.5, -1.0 - 1.0), 1e-9);
  const double v = a * b * c;
  const Eigen::Vector3d pm(v / 12 * (b * b + c * c), v / 12 * (a * a + c * c),
                           v / 12 * (a * a + b * b));
  EXPECT_NEAR((f.principal_moments - pm).norm(), 0.0, 1e-6 * pm.norm());
  // Untilted, z is principal: E_spin = (I_x^2 + I_y^2) / I_z^2 and E_axis = 0.
  const SpinFigures g = spinFigures(meshMoments(transformed(box, Eigen::Matrix3d::Identity(), t)),
                                    spin_point, 2);
  EXPECT_NEAR(g.e_spin, (pm[0] * pm[0] + pm[1] * pm[1]) / (pm[2] * pm[2]), 1e-9);
  EXPECT_NEAR(g.e_axis, 0.0, 1e-15);
  EXPECT_NEAR(g.axis_angle_deg, 0.0, 1e-6);
  // About x (a yo-yo axis): the com offset is measured in y and z, the angle from x is 90 deg
  // (the largest moment is about z).
  const SpinFigures x = spinFigures(m, spin_point, 0);
  EXPECT_NEAR(x.com_offset_mm, std::hypot(-1.0 - 1.0, 20.0 - 0.0), 1e-9);
  EXPECT_NEAR(x.axis_angle_deg, 90.0 - tilt_deg, 1e-9);
  EXPECT_THROW(spinFigures(Moments{}, spin_point, 2), Error);
}

TEST(SpinGoal, MessageNamesTheMissedFigureAndTheMiss) {
  SpinFigures f;
  f.axis = 2;
  f.axis_angle_deg = 0.4;
  f.com_offset_mm = 0.05;
  const SpinTolerance tol;  // 1 deg, 0.1 mm
  EXPECT_TRUE(checkSpinGoal(f, tol).reached);
  EXPECT_TRUE(checkSpinGoal(f, tol).message.empty());
  f.axis_angle_deg = 3.25;
  SpinGoalCheck c = checkSpinGoal(f, tol);
  EXPECT_FALSE(c.reached);
  EXPECT_NE(c.message.find("largest principal axis 3.250 deg from z"), std::string::npos) << c.message;
  EXPECT_NE(c.message.find("missed by 2.250 deg"), std::string::npos) << c.message;
  EXPECT_EQ(c.message.find("centre of mass"), std::string::npos) << c.message;
  f.axis_angle_deg = 0.5;
  f.com_offset_mm = 0.35;
  f.axis = 0;
  c = checkSpinGoal(f, tol);
  EXPECT_FALSE(c.reached);
  EXPECT_NE(c.message.find("centre of mass 0.3500 mm from the spin axis"), std::string::npos)
      << c.message;
  EXPECT_NE(c.message.find("missed by 0.2500 mm"), std::string::npos) << c.message;
  std::string why;
  EXPECT_TRUE(tol.IsValid(&why)) << why;
  SpinTolerance bad;
  bad.com_mm = 0.0;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_EQ(parseSpinAxis("y"), 1);
  EXPECT_THROW(parseSpinAxis("w"), Error);
}

}  // namespace
}  // namespace sfcarve
