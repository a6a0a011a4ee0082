// The pose a model is carved in (docs/method.md section 3.3): as given, settled onto the face
// of its convex hull it comes to rest on, or a given rotation (the orientation search,
// carve/orient_search.h, tries hull faces this way).
//
// Frames. Every position here is in the model frame of prepare.h (mm, +z up after --up,
// gravity along -z). The rotation turns the model about the model frame's origin:
//   settled = rotation * model,
// so in the input frame `settled = rotation * (input - origin_mm) + origin_mm` (origin_mm is
// zero unless the model was recentred, prepare.h). The "settled frame" is the frame every
// later stage and every output works in; rotation^T undoes it.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "sfcarve/core/mesh.h"
#include "sfcarve/core/run_context.h"

namespace sfcarve {

enum class OrientMode {
  kNone,      // the model as given (no hull, no rotation: the outputs are as without the stage)
  kSettle,    // onto the hull face it comes to rest on when put down as given (settle())
  kRotation,  // OrientOptions::rotation as given
};

// "none" | "settle" | "rotation".
const char* orientModeName(OrientMode mode);

struct OrientOptions {
  OrientMode mode = OrientMode::kNone;
  // kRotation: the rotation applied (orthonormal, determinant +1, to 1e-9).
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  bool IsValid(std::string* error) const;
};

// A face of the convex hull: the hull's coplanar triangles merged (adjacent triangles whose
// normals differ by less than kHullFaceMergeRad). Model frame before any rotation, mm.
struct HullFace {
  Eigen::Vector3d normal = -Eigen::Vector3d::UnitZ();  // outward unit normal
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // area centroid of the face, mm
  double area_mm2 = 0.0;
  size_t vertices = 0;    // hull vertices on the face
  double tilt_deg = 0.0;  // angle between `normal` and -z: the tilt that puts it down
};
constexpr double kHullFaceMergeRad = 1e-5;

struct ConvexHull {
  std::vector<Eigen::Vector3d> vertices;  // the extreme points of the mesh, mm
  std::vector<HullFace> faces;            // in the order of their first hull triangle
};
// The convex hull of the mesh's vertices (CGAL convex_hull_3). Throws Error(kBadInput) when
// they span no volume.
ConvexHull convexHullOf(const TriMesh& mesh);

// The rotation by the smallest angle that turns the unit vector `normal` into -z (about the
// horizontal axis normal x -z; for normal = +z, a half turn about x). No turn about the
// vertical: the model keeps its heading.
Eigen::Matrix3d rotationOntoGround(const Eigen::Vector3d& normal);
// Axis (unit; +z for the identity) and angle (degrees, in [0, 180]) of a rotation matrix.
void rotationAxisAngle(const Eigen::Matrix3d& rotation, Eigen::Vector3d* axis, double* angle_deg);

// One tip of the settling: about the support edge or vertex, by the angle at which the next
// hull vertex touches the ground. Axis and pivot in the pose before this tip.
struct TipStep {
  std::string pivot;                                      // "edge" | "vertex"
  Eigen::Vector3d pivot_point = Eigen::Vector3d::Zero();  // on the ground, mm
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();        // horizontal unit axis
  double angle_deg = 0.0;
};

struct OrientResult {
  OrientMode mode = OrientMode::kNone;
  // settled = rotation * model (model frame); identity for kNone and for a model that rests as
  // given (then the mesh is not touched).
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // of `rotation`
  double angle_deg = 0.0;                           // of `rotation`
  bool has_face = false;  // kSettle, kRotation: `face` is the hull face the pose stands on
  HullFace face;          // model frame before the rotation
  // The solid's centre of mass projected on the face's plane: its signed distance inside the
  // face polygon (positive: the solid rests on the face), mm.
  double face_margin_mm = 0.0;
  Eigen::Vector3d com_mm = Eigen::Vector3d::Zero();  // the solid's centre of mass (settled)
  std::vector<TipStep> steps;                        // kSettle: the tips, in order
  size_t hull_vertices = 0, hull_faces = 0;
  double seconds = 0.0;
  bool rotated() const { return rotation != Eigen::Matrix3d::Identity(); }
};

// The hull face a rigid body of uniform density, put down as given (+z up) on a horizontal
// plane, comes to rest on: from the lowest hull points (a vertex, an edge or a face), it tips
// about the point of the support polygon nearest below the centre of mass `com_mm` until the
// centre of mass lies over the polygon (docs/method.md section 3.3). Model frame, mm.
OrientResult settle(const TriMesh& mesh, const Eigen::Vector3d& com_mm,
                    const RunContext& run = RunContext());

// By mode: kNone returns at once; kSettle settles on the solid's centre of mass
// (meshMoments); kRotation reports the given rotation and the hull face it puts down (the
// face whose normal it turns nearest to -z). Throws Error(kBadOptions), Error(kBadInput) (a
// flat model).
OrientResult orientModel(const TriMesh& mesh, const OrientOptions& options,
                         const RunContext& run = RunContext());

// A copy of the mesh with every vertex v replaced by rotation * v.
TriMesh rotatedMesh(const TriMesh& mesh, const Eigen::Matrix3d& rotation);

}  // namespace sfcarve
