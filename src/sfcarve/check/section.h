// Cross-section images of a carve's outputs (OUTDIR/NAME.{stl,vdb,json}) without Blender.
//
// Spaces and units: WORLD millimetres, +z up (the carve's output frame). The section plane is
// {p : p[axis] = at_mm}. The IMAGE has columns i (left to right) and rows j (bottom to top in
// the plane; the PNG stores the top row first). Pixel (i, j) has its centre at plane
// coordinates (u, v) = (u0_mm + (i + 1/2) pixel_mm, v0_mm + (j + 1/2) pixel_mm), where
//   axis x: u = world y, v = world z   (seen from +x)
//   axis y: u = world x, v = world z   (seen from -y)
//   axis z: u = world x, v = world y   (seen from +z, from above)
// worldOf() gives the world point of a pixel centre.
//
// Pixel classes come from slicing the written mesh at the plane (MeshSlicer, slicer.h): the
// outer surface's inside minus the void shells' inside is material, inside a void shell is
// void. Material is split by the `shell` grid of the .vdb (SDF of the carvable region, mm):
// a material pixel whose centre has shell >= 0 lies in the never-carved outer wall ("shell"),
// the rest is carvable "interior" material. Without the grid every material pixel is interior.
//
// Legend (RGB), also drawn over the classes:
//   outside  white         (255, 255, 255)
//   shell    dark grey     (110, 110, 120)   material within shell_mm of the outer surface
//   interior light tan     (222, 200, 160)   carvable material left solid
//   void     red           (220,  40,  40)   carved void
//   support polygon        green  (0, 160, 0): its outline (axis z) or, for x and y, the
//                          polygon's extent along u as a line at the ground height
//   predicted centre of mass   blue cross     (0, 70, 230)
//   measured centre of mass    magenta ring   (200, 0, 200)  (report's measured_on_mesh)
//   scale bar              black, bottom left, scale_bar_mm long
#pragma once
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <optional>
#include <vector>

#include "sfcarve/core/mesh.h"
#include "sfcarve/core/run_context.h"

namespace sfcarve {

enum class PixelClass : uint8_t { kOutside = 0, kShell = 1, kInterior = 2, kVoid = 3 };
constexpr int kNumPixelClasses = 4;

struct SectionOptions {
  int axis = 2;             // 0 = x, 1 = y, 2 = z
  double at_mm = 0.0;       // plane position along the axis, world mm
  double pixel_mm = 0.0;    // pixel size, mm; 0 = auto (longest side max_pixels)
  int max_pixels = 480;     // longest image side when pixel_mm = 0, in [16, 4096]
  double margin_frac = 0.08;  // blank margin around the model's bounds, fraction, [0, 1]
  bool IsValid(std::string* error) const;
};

// What the section marks, read from the carve report (world mm).
struct SectionMarks {
  std::vector<Eigen::Vector2d> support_polygon;  // xy, at z = ground_z_mm
  double ground_z_mm = 0.0;
  Eigen::Vector3d predicted_com = Eigen::Vector3d::Zero();
  Eigen::Vector3d measured_com = Eigen::Vector3d::Zero();
  bool has_marks = false;
  // A float carve: the waterline of the written mesh (world z, mm), drawn across vertical
  // sections.
  std::optional<double> waterline_z_mm;
};

struct SectionResult {
  int axis = 2;
  double at_mm = 0.0;
  int width = 0, height = 0;        // pixels
  double u0_mm = 0.0, v0_mm = 0.0;  // plane coordinates of the image corner (see above)
  double pixel_mm = 1.0;
  std::vector<uint8_t> classes;     // PixelClass per pixel, row j * width + i (j from bottom)
  std::vector<uint8_t> rgb;         // the picture, 3 bytes per pixel, PNG row order (top first)
  std::array<int64_t, kNumPixelClasses> counts{};  // pixels per class
  double scale_bar_mm = 0.0;
  bool has_shell_grid = false;

  PixelClass at(int i, int j) const { return PixelClass(classes[size_t(j) * width + i]); }
  // World point (mm) of the centre of pixel (i, j).
  Eigen::Vector3d worldOf(int i, int j) const;
};

// Sections `mesh` (indexed; outer shells outward, void shells inward, as carve writes them).
// `vdb_path`: empty, or a .vdb file holding the level set "shell" (splits material into shell
// and interior; a missing file or grid leaves has_shell_grid false). The file is read as every
// .vdb is (readVdbGrids, vdb_io.h: probed in a child process first).
// Throws Error(kBadOptions) for invalid options, Error(kBadInput) for an empty mesh, a plane
// that misses the model or a .vdb file that cannot be read (corrupt, truncated).
SectionResult sectionMesh(const TriMesh& mesh, const SectionMarks& marks,
                          const std::string& vdb_path, const SectionOptions& options,
                          const RunContext& run = RunContext());

// Reads OUTDIR/NAME.json (the carve report), the mesh beside it (NAME.stl, .obj or .3mf) and
// NAME.vdb (when present) and sections them. Throws Error(kBadInput) for a missing or
// malformed report or mesh.
SectionResult sectionCarve(const std::string& report_path, const SectionOptions& options,
                           const RunContext& run = RunContext());

// The report's measured centre of mass along `axis` (world mm): the default plane position.
// Throws Error(kBadInput) for a missing or malformed report.
double sectionDefaultPosition(const std::string& report_path, int axis);

// Writes result.rgb as an 8-bit RGB PNG, atomically (the temporary registered in `run`);
// deterministic bytes. Throws Error(kIo).
void writeSectionPng(const std::string& path, const SectionResult& result,
                     const RunContext& run = RunContext());

}  // namespace sfcarve
