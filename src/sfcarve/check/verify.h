// Independent printability and mass-property checker for any closed multi-shell triangle mesh.
//
// Only the mesh is used: no lattice, no dithering, no support rule. The checks are
//   1. topology: closed, consistently oriented, shells, which shells are voids (inward facing);
//   2. mass properties by the divergence theorem (body.h);
//   3. printability as a slicer sees it: each layer is sliced at its centre height and
//      rasterised on a pixel grid (pixel centres, even-odd fill of all contours = material;
//      union of the outer, non-void shells = envelope); layer n is compared with layer n-1;
//   4. optionally standing (--stand) and spinning (--spin) properties.
//
// Spaces: WORLD millimetres, +z is the build direction. The pixel grid is axis-aligned in
// xy: pixel (i, j) has its centre at (grid_origin + ((i + 0.5), (j + 0.5)) * pixel_mm).
// Layer n (n = 0 .. layers-1) is the slice at z_n = z_min + (n + 0.5) * layer_mm, where
// z_min is the lowest vertex. Layer 0 rests on the bed and is never an island or overhang.
//
// Code: verify.cc (checks 1, 2, 4), verify_print.h (check 3, built on slicer.h and
// layer_check.h), verify_report.cc (VerifyReport::toJson and ::summary).
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sfcarve/core/mesh.h"
#include "sfcarve/core/moments.h"
#include "sfcarve/geometry/hydrostatics.h"
#include "sfcarve/core/run_context.h"

namespace sfcarve {

struct VerifyOptions {
  double layer_mm = 0.2;           // layer height, mm, (0, 100]
  double max_overhang_deg = 45.0;  // overhang angle from vertical allowed over voids, [0, 89]
  double pixel_mm = 0.05;          // raster pixel size in xy, mm, (0, 100]
  bool stand = false;              // check that the centre of mass projects inside the support
  bool spin = false;               // report spin properties (informational unless thresholds)
  // The ground contact, as the carve takes it (body.h, section rule): the section at this
  // height above the lowest z, the one PrusaSlicer prints as its first layer (0.175 mm: half
  // its default 0.35 mm first layer).
  double contact_eps_mm = 0.175;
  double min_margin_mm = 0.0;      // stand: fail unless margin > 0 and margin >= this, mm
  // Optional spin thresholds (only with spin = true); <= 0 disables (informational only).
  double max_spin_energy = 0.0;     // fail when E_spin exceeds this
  double max_axis_angle_deg = 0.0;  // fail when the largest principal axis is farther from
                                    // the spin axis, degrees
  double max_com_offset_mm = 0.0;   // fail when the com is farther from the spin axis, mm
  // The spin axis: world axis 0 = x, 1 = y (a yo-yo) or 2 = z (a top, default), through
  // spin_point (world mm) when given, else: axis z: the lowest point of a pointed bottom or
  // the centre of the contact region; axis x or y: the centre of the bounding box.
  int spin_axis = 2;
  std::optional<Eigen::Vector3d> spin_point;
  int worst_layers = 5;             // how many worst layers to list per defect kind, [0, 1000]
  // Float (hydrostatics.h): fail unless the mesh floats upright: heel-free within
  // float_tol_mm, GM >= min_gm_mm (< 0: 2 % of the height), a positive righting arm up to 45
  // degrees of heel both ways. The fluid is displaced by the outer envelope (the shells of
  // positive volume), the mass is that of the material (the enclosed volume, voids removed).
  bool floating = false;
  FloatOptions float_options;       // densities (g/cm^3) and the GZ curve's step
  double float_tol_mm = 0.1;
  double min_gm_mm = -1.0;
  double float_reserve = 0.0;       // the least fraction of the envelope above the water
  bool IsValid(std::string* error) const;
};

// One connected region of defect pixels in one layer.
struct DefectRegion {
  double area_mm2 = 0.0;
  Eigen::Vector2d centroid_mm{0.0, 0.0};  // world xy, mm
  Eigen::Vector2d lo_mm{0.0, 0.0};        // bounding box of the pixels (pixel extents), xy mm
  Eigen::Vector2d hi_mm{0.0, 0.0};
};

// The defects of one kind in one layer.
struct LayerDefects {
  int layer = 0;
  double z_mm = 0.0;      // slicing height of the layer, world mm
  size_t regions = 0;     // connected regions (8-connected pixels)
  double area_mm2 = 0.0;  // total area in this layer
  DefectRegion largest;   // the largest region of the layer
};

// All defects of one kind over all layers.
struct DefectStats {
  size_t regions = 0;               // connected regions summed over layers
  size_t layers = 0;                // layers with at least one region
  double area_mm2 = 0.0;            // total area summed over layers
  std::vector<LayerDefects> worst;  // the layers with the largest area, descending
};

struct VerifyShell {
  size_t triangles = 0;
  double signed_volume_mm3 = 0.0;  // > 0 outward facing
  bool is_void = false;            // inward facing
};

struct VerifyTopology {
  size_t vertices = 0, triangles = 0;  // after welding exactly coincident vertices
  size_t boundary_edges = 0, nonmanifold_edges = 0, misoriented_edges = 0;
  size_t degenerate_triangles = 0;
  std::vector<VerifyShell> shells;
  size_t void_shells = 0;
  bool closed = false;    // every edge used by exactly two triangles
  bool oriented = false;  // no edge used twice in the same direction
};

struct VerifyMass {
  double volume_mm3 = 0.0;
  Eigen::Vector3d centre_of_mass{0.0, 0.0, 0.0};      // world mm
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the centre of mass, unit density,
                                                      // world axes, mm^5
  Eigen::Vector3d principal_moments{0.0, 0.0, 0.0};   // ascending, mm^5
  Eigen::Matrix3d principal_axes = Eigen::Matrix3d::Identity();  // columns, unit
};

struct VerifyPrint {
  int layers = 0;  // number of layers sliced
  double z_min_mm = 0.0, z_max_mm = 0.0;
  Eigen::Vector2d grid_origin_mm{0.0, 0.0};  // world xy of the grid corner
  int grid_width = 0, grid_height = 0;       // pixels
  double overhang_limit_mm = 0.0;  // layer*tan(max_overhang) + pixel: allowed distance to the
                                   // material of the layer below
  DefectStats islands_void;        // material touching nothing below, over a void   (fails)
  DefectStats overhang_void;       // material too far from the layer below, over a void (fails)
  DefectStats islands_external;    // islands outside the envelope below (informational)
  DefectStats overhang_external;   // overhang of the outer surface (informational)
};

struct VerifyStand {
  double ground_z_mm = 0.0;
  std::vector<Eigen::Vector2d> support_polygon;  // CCW, xy mm
  double support_area_mm2 = 0.0;
  Eigen::Vector2d contact_centre_mm{0.0, 0.0};
  Eigen::Vector2d com_xy_mm{0.0, 0.0};
  double margin_mm = 0.0;  // signed distance of the com to the polygon boundary, > 0 inside
  bool stands = false;     // volume > 0, margin > 0 and margin >= min_margin_mm
};

// Spin figures about the spin axis a (VerifyOptions::spin_axis); (b, c) = (a+1, a+2) mod 3,
// i.e. indices (1, 2, 3) below are (x, y, z) for a = z, (y, z, x) for a = x, (z, x, y) for y.
struct VerifySpin {
  bool pointed = false;                     // the bottom is a point (or ridge)
  int axis = 2;                             // spin axis: 0 = x, 1 = y, 2 = z
  Eigen::Vector3d axis_point_mm{0.0, 0.0, 0.0};  // a point of the spin axis, world mm
  Eigen::Vector2d spin_point_mm{0.0, 0.0};  // its xy (the vertical spin axis for a = z)
  double axis_angle_deg = 0.0;  // angle between the largest principal axis and the spin axis
  double com_offset_mm = 0.0;   // distance of the com from the spin axis
  double e_spin = 0.0;          // (I11^2 + I22^2 + 2 I12^2) / I33^2, inertia about the com
  double e_axis = 0.0;          // (I13^2 + I23^2) / I33^2
};

struct VerifyReport {
  VerifyOptions options;
  VerifyTopology topology;
  VerifyMass mass;
  VerifyPrint print;
  bool has_stand = false, has_spin = false, has_float = false;
  VerifyStand stand;
  VerifySpin spin;
  FloatFigures floating;    // VerifyOptions::floating
  double min_gm_mm = 0.0;   // the least GM checked, mm
  std::vector<std::string> failures;  // one line per failed check; empty when passed

  bool passed() const { return failures.empty(); }
  nlohmann::json toJson() const;  // deterministic (no timings)
  std::string summary() const;    // human-readable, several lines
};

// Runs every check. Exactly coincident vertices are welded first (a triangle soup is fine).
// Throws Error(kBadOptions) for invalid options, Error(kBadInput) for a mesh without
// (valid) triangles, with non-finite coordinates or invalid vertex indices, or one too large
// for the pixel grid (over 10^6 layers or 2 * 10^5 pixels across). Parallel over layers with TBB
// (the caller sets the thread count); the result does not depend on the thread count. `run` is
// polled for a cancel once per layer.
VerifyReport verifyMesh(const TriMesh& mesh, const VerifyOptions& options = {},
                        const RunContext& run = RunContext());

}  // namespace sfcarve
