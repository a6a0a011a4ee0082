// Settling (model/orient.h) on bodies whose resting face is known in closed form: a box
// standing on its face, a box tilted onto an edge that falls back or over, an obtuse wedge
// that tips off its base, a tetrahedron put down on a face it cannot stand on, and the stool
// of test_meshes.h tilted onto two feet. Each expected face comes from the geometry (which
// side of the pivot edge the centre of mass lies), not from the code under test; every result
// is also checked for rest: after the rotation the centre of mass lies over the convex hull
// of the lowest vertices, found by brute force.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "sfcarve/core/error.h"
#include "sfcarve/geometry/body.h"
#include "sfcarve/model/orient.h"
#include "sfcarve/model/prepare.h"
#include "test_cli.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {

constexpr double kPi = 3.14159265358979323846;
double rad(double deg) { return deg * kPi / 180.0; }

TriMesh turned(const TriMesh& m, const Eigen::Matrix3d& r) {
  TriMesh out = m;
  for (auto& v : out.vertices) v = r * v;
  return out;
}

Eigen::Vector3d comOf(const TriMesh& m) { return meshMoments(m).centreOfMass(); }

// The signed margin of the com over the hull of the vertices within 1e-6 mm of the lowest
// one, after `r`: brute force over the mesh's own vertices.
double restMargin(const TriMesh& m, const Eigen::Matrix3d& r) {
  const TriMesh t = turned(m, r);
  double low = 1e300;
  for (const auto& v : t.vertices) low = std::min(low, v.z());
  std::vector<Eigen::Vector2d> ground;
  for (const auto& v : t.vertices)
    if (v.z() <= low + 1e-6) ground.push_back(v.head<2>());
  return signedMargin(convexHull(ground), comOf(t).head<2>());
}

// The settled rotation turns `normal` (input frame) onto -z and is a tilt (no turn about z).
void expectDown(const OrientResult& r, const Eigen::Vector3d& normal) {
  EXPECT_NEAR((r.rotation * normal - Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(r.axis.z(), 0.0, 1e-12);  // about a horizontal axis
  EXPECT_NEAR((r.face.normal - normal).norm(), 0.0, 1e-9);
  EXPECT_GT(r.face_margin_mm, 0.0);
}

TEST(Orient, BoxOnItsFaceRestsAsGiven) {
  const TriMesh box = testing::makeBox({0, 0, 0}, {40, 20, 10});
  const OrientResult r = settle(box, comOf(box));
  EXPECT_FALSE(r.rotated());
  EXPECT_TRUE(r.steps.empty());
  EXPECT_NEAR((r.face.normal - Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(r.face.area_mm2, 800.0, 1e-9);
  EXPECT_EQ(r.face.vertices, 4u);
  EXPECT_NEAR(r.face_margin_mm, 10.0, 1e-9);  // the com over (20, 10): 10 mm from y = 0
  EXPECT_EQ(r.hull_faces, 6u);                // the triangles of each side merged
}

// A box a (x) by c (z) turned by beta about y stands on its bottom edge x = a (two corner
// points). Its com is at (a/2, c/2) from the lower left corner: seen from the edge it lies at
// -a/2 cos beta + c/2 sin beta along x, so it falls back onto the bottom face when
// tan(beta) < a / c and over onto the side x = a otherwise.
TEST(Orient, TiltedBoxFallsBackOrOverItsEdge) {
  struct Case {
    double a, c, beta_deg;
  };
  for (const Case& k : {Case{40, 10, 20}, Case{10, 40, 20}, Case{20, 20, 44}, Case{20, 20, 46}}) {
    SCOPED_TRACE(::testing::Message() << "a " << k.a << " c " << k.c << " beta " << k.beta_deg);
    const Eigen::Matrix3d tilt(Eigen::AngleAxisd(rad(k.beta_deg), Eigen::Vector3d::UnitY()));
    const TriMesh box = turned(testing::makeBox({0, 0, 0}, {k.a, 30, k.c}), tilt);
    const OrientResult r = settle(box, comOf(box));
    const bool back = std::tan(rad(k.beta_deg)) < k.a / k.c;
    const Eigen::Vector3d face =
        tilt * (back ? Eigen::Vector3d(0, 0, -1) : Eigen::Vector3d(1, 0, 0));
    expectDown(r, face);
    ASSERT_EQ(r.steps.size(), 1u);
    EXPECT_EQ(r.steps[0].pivot, "edge");
    EXPECT_NEAR(r.angle_deg, back ? k.beta_deg : 90 - k.beta_deg, 1e-9);
    EXPECT_GT(restMargin(box, r.rotation), 0.0);
    EXPECT_LT(restMargin(box, Eigen::Matrix3d::Identity()), 0.0);  // it did not stand as given
  }
}

// A wedge (a prism along y) whose cross-section is the obtuse triangle P0 (0, 0), P1 (L, 0),
// P2 (-s, h): the centroid's x, (L - s) / 3, is negative for s > L, outside the base [0, L],
// so it tips about P0 onto the side P0 P2 (whose outward normal points away from P1).
TEST(Orient, ObtuseWedgeTipsOffItsBase) {
  const double L = 10, s = 30, h = 10, w = 20;
  const Eigen::Vector2d p[3] = {{0, 0}, {L, 0}, {-s, h}};
  TriMesh m;
  for (double y : {0.0, w})
    for (const auto& q : p) m.vertices.emplace_back(q.x(), y, q.y());
  // Vertices 0-2 at y = 0, 3-5 at y = w; the triangle P0 P1 P2 is counter-clockwise in xz.
  m.triangles = {{0, 1, 2}, {3, 5, 4}, {0, 3, 4}, {0, 4, 1},
                 {1, 4, 5}, {1, 5, 2}, {2, 5, 3}, {2, 3, 0}};
  ASSERT_GT(meshMoments(m).v, 0.0);  // outward oriented
  const Eigen::Vector2d e = (p[2] - p[0]).normalized();
  Eigen::Vector3d n(e.y(), 0, -e.x());                            // perpendicular to P0 P2 in xz
  if (n.dot(Eigen::Vector3d(p[1].x(), 0, p[1].y())) > 0) n = -n;  // away from P1
  const OrientResult r = settle(m, comOf(m));
  expectDown(r, n);
  ASSERT_EQ(r.steps.size(), 1u);
  EXPECT_EQ(r.steps[0].pivot, "edge");
  EXPECT_NEAR(r.steps[0].pivot_point.x(), 0.0, 1e-12);
  EXPECT_GT(restMargin(m, r.rotation), 0.0);
}

// A tetrahedron A B C D put down on the face A B C (z = 0) with its com (the mean of the
// vertices) beyond the edge A C (x < 0): it tips about A C onto the face A C D, on which the
// com's projection lies inside (barycentric coordinates computed here).
TEST(Orient, TetrahedronTipsOntoTheFaceUnderItsCentreOfMass) {
  const Eigen::Vector3d A(0, 0, 0), B(10, 0, 0), C(0, 10, 0), D(-30, 5, 6);
  TriMesh m;
  m.vertices = {A, B, C, D};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  ASSERT_GT(meshMoments(m).v, 0.0);
  const Eigen::Vector3d g = (A + B + C + D) / 4;
  ASSERT_LT(g.x(), 0.0);
  Eigen::Vector3d n = (C - A).cross(D - A).normalized();
  if (n.dot(B - A) > 0) n = -n;  // outward: away from B
  // The com projected on the plane A C D lies inside that triangle.
  const Eigen::Vector3d q = g - n.dot(g - A) * n;
  const double total = (C - A).cross(D - A).norm();
  const double la = (C - q).cross(D - q).norm() / total, lc = (D - q).cross(A - q).norm() / total,
               ld = (A - q).cross(C - q).norm() / total;
  ASSERT_NEAR(la + lc + ld, 1.0, 1e-12);
  const OrientResult r = settle(m, comOf(m));
  expectDown(r, n);
  EXPECT_EQ(r.face.vertices, 3u);
  EXPECT_GT(restMargin(m, r.rotation), 0.0);
}

// The stool tilted by gamma about x (its far leg up) touches with the two near feet only; its
// com (over the plate, about 27 mm from the near edge) lies behind that edge for small
// gamma, so it falls back onto its three feet: the settled rotation undoes the tilt.
TEST(Orient, StoolOnTwoFeetFallsBackOntoThree) {
  const TriMesh stool = testing::makeStool();
  ASSERT_GT(meshMoments(stool).v, 0.0);
  const Eigen::Matrix3d tilt(Eigen::AngleAxisd(rad(15), Eigen::Vector3d::UnitX()));
  const TriMesh m = turned(stool, tilt);
  EXPECT_LT(restMargin(m, Eigen::Matrix3d::Identity()), 0.0);
  const OrientResult r = settle(m, comOf(m));
  EXPECT_NEAR((r.rotation * tilt - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9);
  EXPECT_NEAR(r.angle_deg, 15.0, 1e-9);
  EXPECT_EQ(r.face.vertices, 6u);  // the corners of the feet on the hull of the three
  EXPECT_GT(restMargin(m, r.rotation), 5.0);
}

// A lumpy, scan-like blob put down in several poses: wherever it comes to rest, the centre of
// mass lies over the hull of its lowest points (brute force), it is no higher above the ground
// than when put down (each tip lowers it), and the reported face margin is positive.
TEST(Orient, LumpyBlobComesToRestLower) {
  const TriMesh blob = testing::makeLumpyBlob(3);
  const auto height = [](const TriMesh& m) {
    double low = 1e300;
    for (const auto& v : m.vertices) low = std::min(low, v.z());
    return comOf(m).z() - low;
  };
  for (const double deg : {0.0, 35.0, 80.0, 130.0}) {
    SCOPED_TRACE(deg);
    const Eigen::Matrix3d pose(
        Eigen::AngleAxisd(rad(deg), Eigen::Vector3d(1, 2, 0.5).normalized()));
    const TriMesh m = turned(blob, pose);
    const OrientResult r = settle(m, comOf(m));
    EXPECT_GT(restMargin(m, r.rotation), -1e-4);
    EXPECT_GT(r.face_margin_mm, 0.0);
    EXPECT_LE(height(turned(m, r.rotation)), height(m) + 1e-9);
    EXPECT_NEAR(r.axis.z(), 0.0, 1e-12);
  }
}

// A regular octahedron stood on a vertex, its centre of mass exactly above it: balanced, it
// falls to the side of least tip, towards an equatorial vertex (45 deg), is then balanced over
// an edge and falls onto one of the four lower faces, whose normals are (+-1, +-1, -1) / sqrt 3:
// a tilt of acos(1 / sqrt 3) = 54.74 deg.
TEST(Orient, OctahedronBalancedOnAVertexFallsOntoAFace) {
  TriMesh m;
  m.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int top : {4, 5})
    for (const auto& e : std::vector<std::array<int, 2>>{{0, 2}, {2, 1}, {1, 3}, {3, 0}})
      m.triangles.push_back(top == 4 ? std::array<int32_t, 3>{e[0], e[1], top}
                                     : std::array<int32_t, 3>{e[1], e[0], top});
  for (auto& v : m.vertices) v *= 10.0;
  ASSERT_GT(meshMoments(m).v, 0.0);
  const OrientResult r = settle(m, comOf(m));
  ASSERT_EQ(r.steps.size(), 2u);
  EXPECT_EQ(r.steps[0].pivot, "vertex");
  EXPECT_NEAR(r.steps[0].angle_deg, 45.0, 1e-9);
  EXPECT_EQ(r.steps[1].pivot, "edge");
  EXPECT_NEAR(std::abs(r.face.normal.x()), 1 / std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(std::abs(r.face.normal.y()), 1 / std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(r.face.normal.z(), -1 / std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(r.angle_deg, std::acos(1 / std::sqrt(3.0)) * 180 / kPi, 1e-9);
  EXPECT_GT(restMargin(m, r.rotation), 0.0);
}

TEST(Orient, RotationOntoGroundIsTheSmallestTilt) {
  for (const Eigen::Vector3d& n :
       {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 0, 0),
        Eigen::Vector3d(0.3, -0.4, 0.5).normalized(), Eigen::Vector3d(0, 0, 1)}) {
    const Eigen::Matrix3d r = rotationOntoGround(n);
    EXPECT_NEAR((r * n - Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-12);
    EXPECT_NEAR((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
    Eigen::Vector3d axis;
    double deg = 0;
    rotationAxisAngle(r, &axis, &deg);
    EXPECT_NEAR(deg, std::acos(-n.z()) * 180 / kPi, 1e-9);
  }
}

TEST(Orient, FlatModelAndBadRotationAreRefused) {
  TriMesh flat;
  flat.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  flat.triangles = {{0, 1, 2}, {1, 3, 2}};
  try {
    settle(flat, Eigen::Vector3d::Zero());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kBadInput);
  }
  OrientOptions o;
  o.mode = OrientMode::kRotation;
  o.rotation = 2 * Eigen::Matrix3d::Identity();
  std::string err;
  EXPECT_FALSE(o.IsValid(&err));
  EXPECT_NE(err.find("not a rotation"), std::string::npos);
}

// prepare() turns the repaired surface before the level set: a model that rests as given is
// not touched (the same vertices as without the stage), the tilted stool comes out settled.
TEST(Orient, PrepareTurnsTheSurfaceBeforeTheLevelSet) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "sfcarve_orient_test";
  fs::create_directories(dir);
  const fs::path flat = dir / "stool.obj", tilted = dir / "stool_tilted.obj";
  const TriMesh stool = testing::makeStool();
  testing::writeObjFile(flat, stool);
  testing::writeObjFile(
      tilted, turned(stool, Eigen::Matrix3d(Eigen::AngleAxisd(rad(15), Eigen::Vector3d::UnitX()))));
  PrepareOptions po;
  po.lattice.cell_mm = 2;
  const PrepareResult none = prepareSurface(flat.string(), po);
  po.orient.mode = OrientMode::kSettle;
  const PrepareResult same = prepareSurface(flat.string(), po);
  EXPECT_FALSE(same.orient.rotated());
  EXPECT_EQ(same.outer.vertices, none.outer.vertices);
  const PrepareResult settled = prepare(tilted.string(), po);
  EXPECT_TRUE(settled.orient.rotated());
  Eigen::Vector3d lo, hi, lo0, hi0;
  settled.outer.bounds(&lo, &hi);
  none.outer.bounds(&lo0, &hi0);
  // The stool's own box again, to the single precision the OBJ reader (assimp) keeps.
  EXPECT_NEAR((hi - lo - (hi0 - lo0)).norm(), 0.0, 1e-4);
  EXPECT_GT(settled.lattice.grid->size(), 0u);
}

// The CLI on the stool tilted onto two feet: as given its support polygon is two slivers under
// the near feet, far from the centre of mass, so no carving stands it (exit 3, negative
// margin); settled it stands on three feet, the report gives the rotation that undoes the
// tilt, and the written mesh is in the settled frame (verify --stand passes on it). The stool
// as built rests as given: settling writes the same mesh bytes as --orient none (the next
// test).
TEST(Orient, StoolOnTwoFeetStandsOnlyAfterSettling) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "sfcarve_orient_test" / "cli";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const TriMesh stool = testing::makeStool();
  testing::writeObjFile(dir / "stool.obj", stool);
  testing::writeObjFile(
      dir / "tilted.obj",
      turned(stool, Eigen::Matrix3d(Eigen::AngleAxisd(rad(15), Eigen::Vector3d::UnitX()))));
  const std::string common = " --cell 2 --max-base-cut 0.5";
  const auto report = [&](const char* out, const char* name) {
    return nlohmann::json::parse(testing::slurpFile(dir / out / name));
  };
  auto r = testing::runSfcarve(
      "carve " + (dir / "tilted.obj").string() + " -o " + (dir / "none").string() + common, dir);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_LT(report("none", "tilted.json")["support_margin_mm"].get<double>(), 0.0);
  EXPECT_FALSE(report("none", "tilted.json").contains("orient"));
  r = testing::runSfcarve("carve " + (dir / "tilted.obj").string() + " -o " +
                              (dir / "settle").string() + common + " --orient settle",
                          dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = report("settle", "tilted.json");
  EXPECT_GE(j["support_margin_mm"].get<double>(), 1.0);
  EXPECT_EQ(j["orient"]["mode"], "settle");
  EXPECT_NEAR(j["orient"]["angle_deg"].get<double>(), 15.0, 1e-4);
  EXPECT_NEAR(j["orient"]["axis"][0].get<double>(), -1.0, 1e-6);
  // rotation * tilt = identity, row by row (the tilt is about x by 15 deg).
  const Eigen::Matrix3d tilt(Eigen::AngleAxisd(rad(15), Eigen::Vector3d::UnitX()));
  Eigen::Matrix3d rot;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k)
      rot(i, k) = j["orient"]["rotation"][size_t(i)][size_t(k)].get<double>();
  EXPECT_NEAR((rot * tilt - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-5);
  // The three feet (the support polygon spans the stool, 60 x 60 mm) carry it.
  EXPECT_GT(j["contact"]["area_mm2"].get<double>(), 1000.0);
  r = testing::runSfcarve(
      "verify " + (dir / "settle" / "tilted.stl").string() + " --stand --min-margin 1", dir);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("stands"), std::string::npos) << r.out;
}

TEST(Orient, StoolAtRestIsNotTurned) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "sfcarve_orient_test" / "rest";
  fs::remove_all(dir);
  fs::create_directories(dir);
  testing::writeObjFile(dir / "stool.obj", testing::makeStool());
  const std::string common = " --cell 2 --max-base-cut 0.5";
  const auto report = [&](const char* out, const char* name) {
    return nlohmann::json::parse(testing::slurpFile(dir / out / name));
  };
  auto r = testing::runSfcarve(
      "carve " + (dir / "stool.obj").string() + " -o " + (dir / "flat_none").string() + common,
      dir);
  ASSERT_EQ(r.code, 0) << r.err;
  r = testing::runSfcarve("carve " + (dir / "stool.obj").string() + " -o " +
                              (dir / "flat_settle").string() + common + " --orient settle",
                          dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(testing::slurpFile(dir / "flat_none" / "stool.stl"),
            testing::slurpFile(dir / "flat_settle" / "stool.stl"));
  EXPECT_EQ(report("flat_settle", "stool.json")["orient"]["angle_deg"].get<double>(), 0.0);
}

// The base cut comes after the pose: the tilted stool settled and cut 1 mm above its lowest
// point loses the bottom of its three feet, a cap of 3 x 8 x 8 mm^2 (cut before settling, the
// plane would clip two slivers off the near feet's edges).
TEST(Orient, SettledModelIsCutFlatInItsPose) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "sfcarve_orient_test" / "cut";
  fs::remove_all(dir);
  fs::create_directories(dir);
  testing::writeObjFile(dir / "tilted.obj",
                        turned(testing::makeStool(), Eigen::Matrix3d(Eigen::AngleAxisd(
                                                         rad(15), Eigen::Vector3d::UnitX()))));
  const auto r =
      testing::runSfcarve("carve " + (dir / "tilted.obj").string() + " -o " +
                              (dir / "out").string() + " --cell 2 --orient settle --base-cut 1",
                          dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(testing::slurpFile(dir / "out" / "tilted.json"));
  EXPECT_NEAR(j["base_cut"]["cap_area_mm2"].get<double>(), 3 * 64.0, 0.01);
  EXPECT_EQ(j["base_cut"]["cap_loops"].get<int>(), 3);
  EXPECT_NEAR(j["base_cut"]["removed_volume_mm3"].get<double>(), 3 * 64.0, 0.01);
}

// --orient search on the stool tilted by 10 deg onto two feet: the given pose cannot stand
// (negative solid and idealized margins); the face of the three feet, 10 deg from down, is
// found and chosen, its rotation undoes the tilt. With --max-tilt 5 that face is not a
// candidate and the goal is missed (exit 3).
TEST(Orient, SearchFindsTheSmallestTiltThatStands) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "sfcarve_orient_test" / "search";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const Eigen::Matrix3d tilt(Eigen::AngleAxisd(rad(10), Eigen::Vector3d::UnitX()));
  testing::writeObjFile(dir / "tilted.obj", turned(testing::makeStool(), tilt));
  const std::string common = " --cell 2 --max-base-cut 0.5";
  const auto carve = [&](const std::string& in, const std::string& out, const std::string& flags) {
    return testing::runSfcarve(
        "carve " + (dir / in).string() + " -o " + (dir / out).string() + common + " " + flags, dir);
  };
  auto r = carve("tilted.obj", "search", "--orient search");
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(testing::slurpFile(dir / "search" / "tilted.json"));
  const auto& s = j["orient_search"];
  const auto& given = s["candidates"][0];
  EXPECT_TRUE(given["given"].get<bool>());
  EXPECT_LT(given["solid_margin_mm"].get<double>(), 0.0);
  EXPECT_LT(given["idealized_margin_mm"].get<double>(), 1.0);
  const auto& chosen = s["candidates"][s["chosen"].get<size_t>()];
  EXPECT_NEAR(chosen["tilt_deg"].get<double>(), 10.0, 1e-4);
  EXPECT_TRUE(chosen["reaches"].get<bool>());
  EXPECT_GE(chosen["carved_margin_mm"].get<double>(), 1.0);
  for (const auto& c : s["candidates"])  // by tilt, none beyond the maximum
    EXPECT_LE(c["tilt_deg"].get<double>(), 15.0);
  EXPECT_EQ(j["orient"]["mode"], "search");
  Eigen::Matrix3d rot;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k)
      rot(i, k) = j["orient"]["rotation"][size_t(i)][size_t(k)].get<double>();
  EXPECT_NEAR((rot * tilt - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-5);
  EXPECT_GE(j["support_margin_mm"].get<double>(), 1.0);

  r = carve("tilted.obj", "narrow", "--orient search --max-tilt 5");
  EXPECT_EQ(r.code, 3) << r.err;
  j = nlohmann::json::parse(testing::slurpFile(dir / "narrow" / "tilted.json"));
  EXPECT_EQ(j["orient_search"]["candidates"].size(), 1u);  // the given pose alone
  EXPECT_LT(j["support_margin_mm"].get<double>(), 0.0);
}

// A rocker: a prism along y (20 mm) whose cross-section has two bottom faces meeting at the
// lowest edge, tilted 8 deg (left) and 14 deg (right) from down, under a top that is lower on
// the left. As given it touches along the edge: the contact section at 0.175 mm is a strip
// 0.175 / tan 8 + 0.175 / tan 14 = 1.947 mm wide, so no carve gets the centre of mass 1 mm
// inside it (at most half the width). The 14 deg face stands uncarved with a wide margin, the
// 8 deg face only after carving: the search writes the smaller tilt, 8 deg, not the larger
// margin.
TEST(Orient, SearchPrefersTheSmallerTiltToTheLargerMargin) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "sfcarve_orient_test" / "rocker";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::vector<Eigen::Vector2d> p = {
      {-40, 40 * std::tan(rad(8))}, {0, 0}, {40, 40 * std::tan(rad(14))}, {40, 30}, {-40, 20}};
  TriMesh m;  // counter-clockwise in (x, z): the y = 0 cap faces -y
  const int n = int(p.size()), w = 20;
  for (int y : {0, w})
    for (const auto& q : p) m.vertices.emplace_back(q.x(), y, q.y());
  for (int i = 1; i + 1 < n; ++i) {
    m.triangles.push_back({0, i, i + 1});
    m.triangles.push_back({n, n + i + 1, n + i});
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.triangles.push_back({i, n + j, j});
    m.triangles.push_back({i, n + i, n + j});
  }
  ASSERT_GT(meshMoments(m).v, 0.0);
  testing::writeObjFile(dir / "rocker.obj", m);
  const auto r = testing::runSfcarve("carve " + (dir / "rocker.obj").string() + " -o " +
                                         (dir / "out").string() + " --cell 2 --orient search",
                                     dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(testing::slurpFile(dir / "out" / "rocker.json"));
  const auto& c = j["orient_search"]["candidates"];
  ASSERT_EQ(c.size(), 3u);  // the given pose and the two bottom faces
  const double half_strip = 0.5 * (0.175 / std::tan(rad(8)) + 0.175 / std::tan(rad(14)));
  EXPECT_LE(c[0]["idealized_margin_mm"].get<double>(), half_strip + 1e-3);
  EXPECT_NEAR(c[1]["tilt_deg"].get<double>(), 8.0, 1e-6);
  EXPECT_NEAR(c[2]["tilt_deg"].get<double>(), 14.0, 1e-6);
  EXPECT_GE(c[2]["solid_margin_mm"].get<double>(), 1.0);  // 14 deg stands uncarved
  EXPECT_LT(c[1]["solid_margin_mm"].get<double>(), 1.0);  // 8 deg does not
  EXPECT_EQ(j["orient_search"]["chosen"].get<int>(), 1);
  EXPECT_TRUE(c[1]["reaches"].get<bool>());
  EXPECT_TRUE(c[2]["carved_margin_mm"].is_null());  // not carved: a smaller tilt reached
  EXPECT_GE(j["support_margin_mm"].get<double>(), 1.0);
}

// The untilted stool stands as given: the search chooses the given pose and writes the mesh of
// --orient none, byte for byte. --max-tilt belongs to the search and has a range.
TEST(Orient, SearchKeepsAModelThatStandsUntilted) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "sfcarve_orient_test" / "search_flat";
  fs::remove_all(dir);
  fs::create_directories(dir);
  testing::writeObjFile(dir / "stool.obj", testing::makeStool());
  const auto carve = [&](const std::string& in, const std::string& out, const std::string& flags) {
    return testing::runSfcarve("carve " + (dir / in).string() + " -o " + (dir / out).string() +
                                   " --cell 2 --max-base-cut 0.5 " + flags,
                               dir);
  };
  ASSERT_EQ(carve("stool.obj", "flat_none", "").code, 0);
  auto r = carve("stool.obj", "flat_search", "--orient search");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j =
      nlohmann::json::parse(testing::slurpFile(dir / "flat_search" / "stool.json"));
  EXPECT_EQ(j["orient_search"]["chosen"].get<int>(), 0);
  EXPECT_EQ(testing::slurpFile(dir / "flat_none" / "stool.stl"),
            testing::slurpFile(dir / "flat_search" / "stool.stl"));

  r = carve("stool.obj", "refused", "--max-tilt 5");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--max-tilt is an option of --orient search"), std::string::npos) << r.err;
  r = carve("stool.obj", "refused", "--orient search --max-tilt 90");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--max-tilt must be in [0, 90)"), std::string::npos) << r.err;
}

// --orient is the stand goal's: the other goals refuse it in one line (exit 2), as they do a
// value it does not know; --orient none is accepted with every goal.
TEST(Orient, OtherGoalsRefuseOrient) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "sfcarve_orient_test" / "refuse";
  fs::create_directories(dir);
  const std::string in =
      std::string(SFCARVE_SOURCE_DIR) + "/vdb_samples/top_bump.obj -o " + (dir / "out").string();
  for (const char* goal : {"spin", "yoyo --axis x", "float"})
    for (const char* orient : {"settle", "search"}) {
      const auto r =
          testing::runSfcarve("carve " + in + " --goal " + goal + " --orient " + orient, dir);
      EXPECT_EQ(r.code, 2) << goal;
      EXPECT_NE(r.err.find("--orient " + std::string(orient) + " is for --goal stand"),
                std::string::npos)
          << r.err;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
  // --orient none passes the goal's check (the run stops at the next one).
  const auto none =
      testing::runSfcarve("carve " + in + " --goal spin --orient none --max-base-cut 0", dir);
  EXPECT_EQ(none.code, 2);
  EXPECT_NE(none.err.find("--max-base-cut"), std::string::npos) << none.err;
  EXPECT_EQ(none.err.find("--orient"), std::string::npos) << none.err;
  const auto bad = testing::runSfcarve("carve " + in + " --orient sideways", dir);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--orient must be"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "top_bump.stl"));
}

}  // namespace
}  // namespace sfcarve
