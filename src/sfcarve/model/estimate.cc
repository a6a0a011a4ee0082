#include "sfcarve/model/estimate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "sfcarve/core/error.h"
#include "sfcarve/lattice/lattice.h"
#include "sfcarve/lattice/lattice_geometry.h"
#include "sfcarve/model/shell.h"

namespace sfcarve {
namespace {

// Coarse per-item costs, measured on the sample carves (tower, spheres, ellipsoid at their
// defaults: ~30k cells, ~1e7 voxels): bytes and seconds per cell / per band voxel.
constexpr double kBytesPerCell = 6e3;
constexpr double kBytesPerVoxel = 24;
constexpr double kBytesPerScannedCell = 16;
constexpr double kSecondsPerCell = 1e-3;
constexpr double kSecondsPerVoxel = 2e-7;
constexpr double kSecondsPerScannedCell = 2e-7;
// Float coordinates of the level set (index space) resolve 1/16 voxel up to 2^20 voxels.
constexpr double kMaxIndexCoordinate = 1 << 20;


std::string g3(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2g", v);
  return b;
}

// Rounds up to two significant digits.
double roundUp2(double v) {
  if (!(v > 0) || !std::isfinite(v)) return v;
  const double p = std::pow(10.0, std::floor(std::log10(v)) - 1);
  return std::ceil(v / p - 1e-9) * p;
}

struct Inputs {
  Eigen::Vector3d size;
  double area = 0, volume = 0, alpha = 30, shell = 0;
};

// The estimate's inputs from the model; *lo / *hi get its bounding box, mm.
Inputs inputsOf(const TriMesh& outer, double volume_mm3, double alpha_deg, double shell_mm,
                Eigen::Vector3d* lo, Eigen::Vector3d* hi) {
  *lo = Eigen::Vector3d::Zero();
  *hi = Eigen::Vector3d::Zero();
  outer.bounds(lo, hi);
  Inputs in;
  in.size = *hi - *lo;
  in.area = outer.area();
  in.volume = volume_mm3;
  in.alpha = alpha_deg;
  in.shell = shell_mm;
  return in;
}

WorkEstimate estimateFrom(const Inputs& in, double cell, double voxel) {
  WorkEstimate e;
  const LatticeGeometry g = LatticeGeometry::make(cell, in.alpha);
  const double cv = std::abs(g.det());
  const double reach = cellCircumradius(g) + 2 * voxel;
  const double band = in.shell + reach + 6 * voxel;  // in + ex bands of shell.cc, mm
  e.cells = std::abs(in.volume) / cv;
  const Eigen::Vector3d pad = in.size.array() + 2 * cellCircumradius(g);
  e.scanned_cells = 2.0 * pad.prod() / cv;  // the sheared lattice's box is larger
  const Eigen::Vector3d vpad = in.size.array() + 6 * voxel;
  e.voxels = std::min(in.area * band / (voxel * voxel * voxel), vpad.prod() / std::pow(voxel, 3));
  e.bytes = e.cells * kBytesPerCell + e.voxels * kBytesPerVoxel +
            e.scanned_cells * kBytesPerScannedCell;
  e.seconds = e.cells * kSecondsPerCell + e.voxels * kSecondsPerVoxel +
              e.scanned_cells * kSecondsPerScannedCell;
  return e;
}

// Smallest x in [lo, hi] with ok(x), assuming ok is monotone (false below, true above).
template <class F>
double smallestFitting(double lo, double hi, F ok) {
  if (!ok(hi)) return hi;
  for (int i = 0; i < 80; ++i) {
    const double mid = std::sqrt(lo * hi);
    if (ok(mid)) hi = mid;
    else lo = mid;
  }
  return roundUp2(hi);
}

}  // namespace

bool WorkLimits::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(max_cells >= 1) || !std::isfinite(max_cells)) return fail("WorkLimits::max_cells must be >= 1");
  if (!(max_voxels >= 1) || !std::isfinite(max_voxels)) return fail("WorkLimits::max_voxels must be >= 1");
  if (!(max_memory_bytes >= 0) || !std::isfinite(max_memory_bytes))
    return fail("the memory limit must be >= 0 bytes (0 = the available memory)");
  return true;
}

double availableMemoryBytes() {
  std::ifstream f("/proc/meminfo");
  std::string key;
  double kb = 0;
  std::string unit;
  while (f >> key >> kb >> unit)
    if (key == "MemAvailable:") return kb * 1024.0;
  return 0;
}

WorkEstimate estimateWork(const TriMesh& outer, double volume_mm3, double cell_mm,
                          double alpha_deg, double voxel_mm, double shell_mm) {
  Eigen::Vector3d lo, hi;
  const Inputs in = inputsOf(outer, volume_mm3, alpha_deg, std::max(0.0, shell_mm), &lo, &hi);
  return estimateFrom(in, cell_mm, voxel_mm);
}

WorkEstimate checkWorkEstimate(const TriMesh& outer, double volume_mm3, double cell_mm,
                               double alpha_deg, double voxel_mm, double shell_mm,
                               const WorkLimits& limits, bool voxel_auto) {
  std::string why;
  if (!limits.IsValid(&why)) throwError(ErrorCode::kBadOptions, why);
  Eigen::Vector3d lo, hi;
  const Inputs in = inputsOf(outer, volume_mm3, alpha_deg, shell_mm, &lo, &hi);
  const double far = std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
  if (far / voxel_mm > kMaxIndexCoordinate) {
    std::ostringstream m;
    m << "the model lies " << g3(far) << " mm from the origin, " << g3(far / voxel_mm)
      << " voxels of " << voxel_mm << " mm (more than " << g3(kMaxIndexCoordinate)
      << "): the level set's float coordinates cannot resolve a voxel there; move the model "
         "near the origin (its bounding box centre is at "
      << g3(0.5 * (lo.x() + hi.x())) << ", " << g3(0.5 * (lo.y() + hi.y())) << ", "
      << g3(0.5 * (lo.z() + hi.z())) << " mm) or use a larger ShellOptions::voxel_mm";
    throwError(ErrorCode::kBadInput, m.str(), "ShellOptions::voxel_mm");
  }
  const WorkEstimate e = estimateFrom(in, cell_mm, voxel_mm);
  const double mem = limits.max_memory_bytes > 0 ? limits.max_memory_bytes : availableMemoryBytes();
  auto summary = [&](const WorkEstimate& w) {
    return "~" + g3(w.cells) + " cells, ~" + g3(w.voxels) + " voxels, ~" +
           g3(w.bytes / 1048576.0) + " MiB";
  };
  // Cells (and the memory they take): the cell size that fits.
  auto cells_ok = [&](double c) {
    const WorkEstimate w = estimateFrom(in, c, voxel_auto ? autoVoxelSize(in.size, c) : voxel_mm);
    return w.cells <= limits.max_cells && w.scanned_cells <= 1000 * limits.max_cells &&
           (mem <= 0 || w.bytes <= mem);
  };
  auto voxels_ok = [&](double v) {
    const WorkEstimate w = estimateFrom(in, cell_mm, v);
    return w.voxels <= limits.max_voxels && (mem <= 0 || w.bytes <= mem);
  };
  const double L = std::max(in.size.maxCoeff(), 1e-9);
  std::ostringstream m;
  if (e.cells > limits.max_cells || e.scanned_cells > 1000 * limits.max_cells) {
    m << "LatticeOptions::cell_mm " << cell_mm << " gives ~" << g3(e.cells) << " cells (> WorkLimits::max_cells "
      << g3(limits.max_cells) << "); LatticeOptions::cell_mm " << smallestFitting(cell_mm, 2 * L, cells_ok)
      << " fits";
    throwError(ErrorCode::kBadOptions, m.str(), "LatticeOptions::cell_mm");
  }
  if (e.voxels > limits.max_voxels) {
    m << "ShellOptions::voxel_mm " << voxel_mm << " gives ~" << g3(e.voxels)
      << " level-set voxels (> WorkLimits::max_voxels " << g3(limits.max_voxels)
      << "); ShellOptions::voxel_mm " << smallestFitting(voxel_mm, L, voxels_ok) << " fits";
    throwError(ErrorCode::kBadOptions, m.str(), "ShellOptions::voxel_mm");
  }
  if (mem > 0 && e.bytes > mem) {
    const bool cells_heavy = e.cells * kBytesPerCell >= e.voxels * kBytesPerVoxel;
    m << "the run needs " << summary(e) << ", more than the " << g3(mem / 1048576.0)
      << " MiB of memory available; ";
    if (cells_heavy)
      m << "LatticeOptions::cell_mm " << smallestFitting(cell_mm, 2 * L, cells_ok) << " fits";
    else
      m << "ShellOptions::voxel_mm " << smallestFitting(voxel_mm, L, voxels_ok) << " fits";
    throwError(ErrorCode::kBadOptions, m.str(), cells_heavy ? "LatticeOptions::cell_mm" : "ShellOptions::voxel_mm");
  }
  return e;
}

}  // namespace sfcarve
