#include "sfcarve/lattice/integrals.h"

#include <cmath>
#include <string>

#include "sfcarve/core/error.h"

namespace sfcarve {

namespace {

// Volume of the box with lattice widths w (all > 0). Shared by boxFromCentre() and
// hollowBoxFirstMoments(), so their volumes are the same bits.
inline double boxVolume(const LatticeGeometry& geom, const Eigen::Vector3d& w) {
  return std::abs(geom.det()) * w.x() * w.y() * w.z();
}

// Centre (relative to the reference, mm) of the box with lattice bounds lo..hi; shared as above.
inline Eigen::Vector3d boxCentre(const LatticeGeometry& geom, const Eigen::Vector3d& lo,
                                 const Eigen::Vector3d& hi, const Eigen::Vector3d& ref) {
  return (geom.origin - ref) + geom.A * (0.5 * (lo + hi));
}

// Moments of the box with centre c (relative to the reference, mm) and lattice widths w.
Moments boxFromCentre(const LatticeGeometry& geom, const Eigen::Vector3d& c,
                      const Eigen::Vector3d& w) {
  Moments m;
  if (!(w.x() > 0.0 && w.y() > 0.0 && w.z() > 0.0)) return m;
  const double v = boxVolume(geom, w);
  const Eigen::Matrix3d aw = geom.A * w.asDiagonal();  // columns w_k a_k
  m.v = v;
  m.p = v * c;
  m.pp = v * (c * c.transpose() + aw * aw.transpose() / 12.0);
  return m;
}

}  // namespace

Moments boxMoments(const LatticeGeometry& geom, const Eigen::Vector3d& lo,
                   const Eigen::Vector3d& hi, const Eigen::Vector3d& ref) {
  const Eigen::Vector3d c = boxCentre(geom, lo, hi, ref);
  return boxFromCentre(geom, c, hi - lo);
}

Moments shiftMoments(const Moments& m, const Eigen::Vector3d& r0, const Eigen::Vector3d& r1) {
  const Eigen::Vector3d d = r0 - r1;
  Moments out;
  out.v = m.v;
  out.p = m.p + m.v * d;
  out.pp = m.pp + d * m.p.transpose() + m.p * d.transpose() + m.v * d * d.transpose();
  return out;
}

Eigen::Vector3d cellCentre(const LatticeGeometry& geom, const Ijk& cell) {
  return geom.toWorld(cell.cast<double>() + Eigen::Vector3d::Constant(0.5));
}

Moments hollowBoxMoments(const LatticeGeometry& geom, const Ijk& cell, double tau,
                         const Eigen::Vector3d& ref) {
  const double w = 1.0 - 2.0 * tau;
  const Eigen::Vector3d c =
      (geom.origin - ref) + geom.A * (cell.cast<double>() + Eigen::Vector3d::Constant(0.5));
  return boxFromCentre(geom, c, Eigen::Vector3d::Constant(w));
}

Moments hollowBoxMomentsDerivative(const LatticeGeometry& geom, const Ijk& cell, double tau,
                                   const Eigen::Vector3d& ref) {
  Moments d;
  const double w = 1.0 - 2.0 * tau;
  if (!(w > 0.0)) return d;
  const double det = std::abs(geom.det());
  const Eigen::Vector3d c =
      (geom.origin - ref) + geom.A * (cell.cast<double>() + Eigen::Vector3d::Constant(0.5));
  const double w2 = w * w;
  d.v = -6.0 * det * w2;
  d.p = d.v * c;
  d.pp = d.v * c * c.transpose() - (10.0 / 12.0) * det * w2 * w2 * geom.A * geom.A.transpose();
  return d;
}

Moments hollowBoxMoments(const LatticeGeometry& geom, const Ijk& cell, const FaceOffsets& off,
                         const Eigen::Vector3d& ref) {
  const Eigen::Vector3d base = cell.cast<double>();
  const Eigen::Vector3d lo = base + Eigen::Vector3d(off[0], off[2], off[4]);
  const Eigen::Vector3d hi = base + Eigen::Vector3d(1.0 - off[1], 1.0 - off[3], 1.0 - off[5]);
  return boxMoments(geom, lo, hi, ref);
}

void hollowBoxFirstMoments(const LatticeGeometry& geom, const Ijk& cell, const FaceOffsets& off,
                           const Eigen::Vector3d& ref, double* v, Eigen::Vector3d* p) {
  // The steps of hollowBoxMoments(geom, cell, off, ref) -> boxMoments -> boxFromCentre.
  const Eigen::Vector3d base = cell.cast<double>();
  const Eigen::Vector3d lo = base + Eigen::Vector3d(off[0], off[2], off[4]);
  const Eigen::Vector3d hi = base + Eigen::Vector3d(1.0 - off[1], 1.0 - off[3], 1.0 - off[5]);
  const Eigen::Vector3d c = boxCentre(geom, lo, hi, ref);
  const Eigen::Vector3d w = hi - lo;
  if (!(w.x() > 0.0 && w.y() > 0.0 && w.z() > 0.0)) {
    *v = 0.0;
    p->setZero();
    return;
  }
  *v = boxVolume(geom, w);
  *p = *v * c;
}

Moments voidMoments(const Structure& s, const Eigen::Vector3d& ref) {
  Moments sum;
  if (!s.grid) return sum;
  const CellGrid& g = *s.grid;
  if (s.off.size() != g.size()) {
    throwError(ErrorCode::kInternal, "voidMoments: structure has " + std::to_string(s.off.size()) +
                                         " offsets for " + std::to_string(g.size()) + " cells");
  }
  for (size_t n = 0; n < g.size(); ++n) {
    sum += hollowBoxMoments(g.geom, g.cells[n], s.off[n], ref);
  }
  return sum;
}

}  // namespace sfcarve
