// Slicing a closed triangle mesh into per-layer pixel rasters, as a slicer sees it.
//
// Spaces: WORLD millimetres, +z is the build direction; INDEX space of the pixel grid,
// column i and row j. Pixel (i, j) has its centre at world
// (x0_mm + (i + 0.5) * pixel_mm, y0_mm + (j + 0.5) * pixel_mm). Layer n is the horizontal
// plane z_n = z_min_mm + (n + 0.5) * layer_mm. A pixel belongs to a slice when its centre
// is inside: along row j the contours are crossed at world x values (on the row's centre
// line), and the pixels of a filled interval are those with centre x in [enter, leave).
// Likewise in y, a contour edge crosses the centre lines y in [its lowest y, its highest y),
// so a row whose centre line runs along the bottom edge of a slice is inside, along the top
// edge outside.
#pragma once
#include <cmath>
#include <cstdint>
#include <vector>

#include "sfcarve/core/mesh.h"
#include "sfcarve/check/span_raster.h"

namespace sfcarve {

// An axis-aligned pixel grid in the xy plane.
struct PixelGrid {
  double x0_mm = 0.0, y0_mm = 0.0;  // world xy of the grid corner (corner of pixel (0, 0))
  double pixel_mm = 1.0;            // pixel size, mm, > 0
  int width = 0, height = 0;        // pixels in x and y

  // World y of the centres of row j.
  double yc(int j) const { return y0_mm + (double(j) + 0.5) * pixel_mm; }
  // The first column whose centre is >= x (world mm), clamped to [0, width].
  int32_t column(double x) const {
    const double f = std::ceil((x - x0_mm) / pixel_mm - 0.5);
    if (f <= 0.0) return 0;
    if (f >= double(width)) return width;
    return int32_t(f);
  }
};

// Buffers reused from layer to layer by one thread (capacity only, no state between calls).
struct SliceScratch {
  struct Crossing {
    int32_t row;    // grid row whose centre line the contour crosses
    double x;       // world x of the crossing
    int8_t w;       // winding change moving in +x: +1 entering a CCW contour, -1 leaving it
    uint8_t outer;  // 1 when the triangle belongs to an outer (non-void) shell
  };
  std::vector<Crossing> cross, sorted;
  std::vector<int32_t> first, pos;
};

// Slices a mesh at the centre heights of `layers` layers. Outward-facing shells give
// counter-clockwise contours (seen from +z), inward-facing void shells clockwise ones.
// Construction sorts the triangles into layers; slice() is const and may be called from
// several threads at once, each with its own scratch. The mesh and the flags must outlive the
// slicer; vertex indices must be valid.
class MeshSlicer {
 public:
  // outer[t] = 1 for triangles of outer (non-void) shells, 0 for void shells; one per triangle.
  MeshSlicer(const TriMesh& mesh, const std::vector<uint8_t>& outer, const PixelGrid& grid,
             double z_min_mm, double layer_mm, int layers);
  // The slicer keeps references: temporaries would dangle.
  MeshSlicer(TriMesh&&, const std::vector<uint8_t>&, const PixelGrid&, double, double,
             int) = delete;
  MeshSlicer(const TriMesh&, std::vector<uint8_t>&&, const PixelGrid&, double, double,
             int) = delete;

  int layers() const { return layers_; }
  const PixelGrid& grid() const { return grid_; }
  // Slicing height of layer n, world mm.
  double z(int n) const { return z_min_ + (double(n) + 0.5) * layer_; }

  // Rasters of layer n (0 <= n < layers()), each with grid().height rows:
  //   material: even-odd fill of the contours of all triangles;
  //   envelope: positive-winding fill of the contours of the outer shells only, i.e. the
  //             union of the solids they bound, the voids inside them included.
  // A triangle is cut when some vertex has z <= z(n) and some vertex z > z(n).
  void slice(int n, SpanRaster* material, SpanRaster* envelope, SliceScratch* scratch) const;

 private:
  // Crossing of edge (a, b) with the plane z = zc, computed in a canonical vertex order so
  // that the two triangles sharing the edge produce bit-identical points.
  Eigen::Vector2d edgePoint(int32_t a, int32_t b, double zc) const;

  const TriMesh& mesh_;
  const std::vector<uint8_t>& outer_;
  PixelGrid grid_;
  double z_min_, layer_;
  int layers_;
  std::vector<int32_t> start_, tris_;  // triangles cut by layer n: tris_[start_[n], start_[n+1])
};

}  // namespace sfcarve
