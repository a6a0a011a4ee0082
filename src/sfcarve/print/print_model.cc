#include "sfcarve/print/print_model.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "sfcarve/core/error.h"
#include "sfcarve/lattice/integrals.h"

namespace sfcarve {

namespace {

bool hasVoid(const FaceOffsets& o) {
  return o[0] + o[1] < 1.0 && o[2] + o[3] < 1.0 && o[4] + o[5] < 1.0;
}

// Lowest and highest world z of the lattice box [lo, hi].
std::pair<double, double> zRange(const LatticeGeometry& geom, const Eigen::Vector3d& lo,
                                 const Eigen::Vector3d& hi) {
  double a = geom.toWorld(lo).z(), b = a;
  for (int i = 0; i < 3; ++i) {
    const double d = geom.A(2, i) * (hi[i] - lo[i]);
    (d < 0.0 ? a : b) += d;
  }
  return {a, b};
}

Eigen::Vector3d lowCorner(const Ijk& cell, const FaceOffsets& o) {
  return cell.cast<double>() + Eigen::Vector3d(o[0], o[2], o[4]);
}
Eigen::Vector3d highCorner(const Ijk& cell, const FaceOffsets& o) {
  return cell.cast<double>() + Eigen::Vector3d(1.0 - o[1], 1.0 - o[3], 1.0 - o[5]);
}

// Moments of {t in [0,1]^3 : b.t <= s} mapped by x = B t (local coordinates), from the 8
// orthants at the cube's vertices: 1_cube = sum_S (-1)^|S| 1[t >= e_S], and each orthant cut by
// the plane is a simplex (b > 0).
Moments cutCube(const Eigen::Matrix3d& B, const Eigen::Vector3d& b, double s) {
  Moments m;
  const double det = std::abs(B.determinant()), bprod = b[0] * b[1] * b[2];
  for (int S = 0; S < 8; ++S) {
    Eigen::Vector3d q = Eigen::Vector3d::Zero();
    double sp = s;
    int n = 0;
    for (int i = 0; i < 3; ++i)
      if (S >> i & 1) {
        q += B.col(i);
        sp -= b[i];
        ++n;
      }
    if (!(sp > 0.0)) continue;
    const double vol = det * sp * sp * sp / (6.0 * bprod);
    std::array<Eigen::Vector3d, 4> v = {q, q + (sp / b[0]) * B.col(0), q + (sp / b[1]) * B.col(1),
                                        q + (sp / b[2]) * B.col(2)};
    const Eigen::Vector3d sum = v[0] + v[1] + v[2] + v[3];
    Eigen::Matrix3d pp = sum * sum.transpose();
    for (const auto& x : v) pp += x * x.transpose();
    const double sgn = (n & 1) ? -1.0 : 1.0;
    m.v += sgn * vol;
    m.p += (sgn * vol / 4.0) * sum;
    m.pp += (sgn * vol / 20.0) * pp;
  }
  return m;
}

// Solid-cap bands [z_low - below, z_low] and [z_high, z_high + above] of a void.
void addCaps(const LatticeGeometry& geom, const Ijk& cell, const FaceOffsets& o,
             const PrintModel& pm, std::vector<std::pair<double, double>>* bands) {
  const auto [zl, zh] = zRange(geom, lowCorner(cell, o), highCorner(cell, o));
  if (pm.cap_below_mm > 0.0) bands->emplace_back(zl - pm.cap_below_mm, zl);
  if (pm.cap_above_mm > 0.0) bands->emplace_back(zh, zh + pm.cap_above_mm);
}

// Sorted, merged (disjoint) intervals.
std::vector<std::pair<double, double>> merged(std::vector<std::pair<double, double>> v) {
  std::sort(v.begin(), v.end());
  std::vector<std::pair<double, double>> out;
  for (const auto& iv : v) {
    if (!out.empty() && iv.first <= out.back().second)
      out.back().second = std::max(out.back().second, iv.second);
    else
      out.push_back(iv);
  }
  return out;
}

Moments scaled(Moments m, double k) {
  m.v *= k;
  m.p *= k;
  m.pp *= k;
  return m;
}

// Cura's caps of the void `off` of `cell` (print_model.h, "Cura"): the void box moved down by
// cap_below_mm within [z_low - cap_below_mm, z_low] and up by cap_above_mm within [z_high,
// z_high + cap_above_mm], less the part inside the void's own perimeter box E.
Moments curaCaps(const LatticeGeometry& geom, const Ijk& cell, const FaceOffsets& off,
                 const PrintModel& pm, const Eigen::Vector3d& ref) {
  const Eigen::Vector3d lo = lowCorner(cell, off), hi = highCorner(cell, off);
  const auto [zl, zh] = zRange(geom, lo, hi);
  FaceOffsets e;
  for (int k = 0; k < 6; ++k) e[size_t(k)] = std::max(off[size_t(k)] - pm.wall_lat, 0.0);
  const Eigen::Vector3d elo = lowCorner(cell, e), ehi = highCorner(cell, e);
  const Eigen::Matrix3d inv = geom.A.inverse();
  Moments m;
  for (const double t : {-pm.cap_below_mm, pm.cap_above_mm}) {
    if (t == 0.0) continue;
    const Eigen::Vector3d shift = inv * Eigen::Vector3d(0.0, 0.0, t);
    const Eigen::Vector3d clo = lo + shift, chi = hi + shift;
    const double z1 = t < 0.0 ? zl + t : zh, z2 = t < 0.0 ? zl : zh + t;
    m += boxBandMoments(geom, clo, chi, z1, z2, ref);
    m -= boxBandMoments(geom, clo.cwiseMax(elo), chi.cwiseMin(ehi), z1, z2, ref);
  }
  return m;
}

}  // namespace

PrintSettings curaDefaults(double infill_fraction) {
  PrintSettings ps;
  ps.slicer = "cura";
  ps.infill_fraction = infill_fraction;
  ps.perimeters = 2;
  ps.extrusion_width_mm = 0.4;
  ps.top_solid_layers = 4;
  ps.bottom_solid_layers = 4;
  ps.layer_height_mm = 0.2;
  ps.first_layer_height_mm = 0.2;
  ps.fill_pattern = infill_fraction < 1.0 ? "grid" : "lines";
  return ps;
}

double curaInfillFraction(const std::string& pattern, double line_width_mm,
                          double line_distance_mm) {
  if (!(line_distance_mm > 0.0)) return 0.0;
  return std::min(1.0, curaLinesPerLayer(pattern) * line_width_mm / line_distance_mm);
}

double curaLinesPerLayer(const std::string& pattern) {
  double lines = 1.0;
  if (pattern == "grid" || pattern == "tetrahedral" || pattern == "quarter_cubic") lines = 2.0;
  if (pattern == "triangles" || pattern == "trihexagon" || pattern == "cubic" ||
      pattern == "cubicsubdiv")
    lines = 3.0;
  if (pattern == "lightning") lines = 1.6;
  return lines;
}

PrintSettings prusaSlicerDefaults(double infill_fraction) {
  PrintSettings ps;
  ps.infill_fraction = infill_fraction;
  ps.perimeters = 3;
  ps.extrusion_width_mm = 0.45;
  ps.top_solid_layers = 3;
  ps.bottom_solid_layers = 3;
  ps.layer_height_mm = 0.3;
  ps.first_layer_height_mm = 0.35;
  ps.fill_pattern = infill_fraction < 1.0 ? "stars" : "rectilinear";
  return ps;
}

double perimeterThicknessMm(const PrintSettings& ps) {
  const double h = ps.layer_height_mm, w = ps.extrusion_width_mm;
  if (ps.cura()) return ps.perimeters * w;  // rectangular beads
  return ps.perimeters * std::max(0.0, w - h * (1.0 - M_PI / 4.0));
}

double perimeterDepthMm(const PrintSettings& ps) { return ps.perimeters * ps.extrusion_width_mm; }
double topSkinMm(const PrintSettings& ps) { return ps.top_solid_layers * ps.layer_height_mm; }
double bottomSkinMm(const PrintSettings& ps) {
  return ps.bottom_solid_layers * ps.layer_height_mm;
}
double minShellForPrintMm(const PrintSettings& ps) {
  return std::max({perimeterDepthMm(ps), topSkinMm(ps), bottomSkinMm(ps)});
}

double minCellForPrintMm(const PrintSettings& ps, double t_min_mm, double alpha_deg) {
  const double f = ps.infill_fraction;
  if (!(f < 1.0) || !(f > 0.0)) return 0.0;
  const double ratio = LatticeGeometry::make(1.0, alpha_deg).delta();  // delta per mm of edge
  const double edge = (2.0 * perimeterThicknessMm(ps) + 2.0 * t_min_mm) / ratio;
  const double p = std::pow(10.0, std::floor(std::log10(edge)) - 1);
  return std::ceil(edge / p - 1e-9) * p;
}

PrintModel PrintModel::make(const PrintSettings& ps, const LatticeGeometry& geom) {
  PrintModel pm;
  pm.infill = std::clamp(ps.infill_fraction, 0.0, 1.0);
  const Eigen::Vector3d n = geom.A.col(1).cross(geom.A.col(2)).normalized();
  pm.wall_mm = perimeterThicknessMm(ps) * std::hypot(n.x(), n.y());
  pm.wall_lat = pm.wall_mm / geom.delta();
  if (!pm.solid()) {
    pm.cap_below_mm = topSkinMm(ps);
    pm.cap_above_mm = bottomSkinMm(ps);
    pm.cura_caps = ps.cura();
  }
  return pm;
}

Moments boxBandMoments(const LatticeGeometry& geom, const Eigen::Vector3d& lo,
                       const Eigen::Vector3d& hi, double z1, double z2,
                       const Eigen::Vector3d& ref) {
  const Eigen::Vector3d w = hi - lo;
  if (!(w.minCoeff() > 0.0) || !(z2 > z1)) return Moments();
  Eigen::Matrix3d B = geom.A * w.asDiagonal();
  Eigen::Vector3d x0 = geom.toWorld(lo);
  for (int i = 0; i < 3; ++i)  // orient every edge upwards
    if (B(2, i) < 0.0) {
      x0 += B.col(i);
      B.col(i) = -B.col(i);
    }
  const Eigen::Vector3d b = B.row(2).transpose();
  const double zmax = x0.z() + b.sum();
  if (!(b.minCoeff() > 0.0)) throwError(ErrorCode::kInternal, "boxBandMoments: horizontal edge");
  z1 = std::max(z1, x0.z());
  z2 = std::min(z2, zmax);
  if (!(z2 > z1)) return Moments();
  if (z1 <= x0.z() && z2 >= zmax) return boxMoments(geom, lo, hi, ref);
  Moments m = cutCube(B, b, z2 - x0.z());
  if (z1 > x0.z()) m -= cutCube(B, b, z1 - x0.z());
  return shiftMoments(m, x0, ref);
}

Moments removedMoments(const LatticeGeometry& geom, const Ijk& cell, const FaceOffsets& off,
                       const PrintModel& pm, const Eigen::Vector3d& ref) {
  Moments v = hollowBoxMoments(geom, cell, off, ref);
  if (pm.solid() || !(v.v > 0.0)) return v;
  FaceOffsets e;
  for (int k = 0; k < 6; ++k) e[size_t(k)] = std::max(off[size_t(k)] - pm.wall_lat, 0.0);
  return v - scaled(hollowBoxMoments(geom, cell, e, ref), 1.0 - pm.infill);
}

Moments removedMoments(const LatticeGeometry& geom, const Ijk& cell, const FaceOffsets& off,
                       const std::array<const FaceOffsets*, 6>& nb, const PrintModel& pm,
                       const Eigen::Vector3d& ref) {
  if (pm.solid()) return hollowBoxMoments(geom, cell, off, ref);
  FaceOffsets slab{};
  bool any = false;
  for (int k = 0; k < 6; ++k) {
    const FaceOffsets* n = nb[size_t(k)];
    if (!n || !hasVoid(*n)) continue;
    const double t = (*n)[size_t(k ^ 1)];  // the neighbour's wall on the shared face
    if (!(t + off[size_t(k)] > 0.0)) continue;  // opened face
    slab[size_t(k)] = std::clamp(pm.wall_lat - t, 0.0, 1.0);
    any = any || slab[size_t(k)] > 0.0;
  }
  const bool own = hasVoid(off);
  std::vector<std::pair<double, double>> bands;  // solid caps of this and the neighbours' voids
  // Cura's caps are counted whole for their own void (curaCaps), not as bands across cells.
  const double k = 1.0 - pm.infill;
  const Moments cura =
      own && pm.cura_caps ? scaled(curaCaps(geom, cell, off, pm, ref), k) : Moments();
  if (own && !pm.cura_caps) addCaps(geom, cell, off, pm, &bands);
  for (int q = 0; q < 6 && !pm.cura_caps; ++q) {
    const FaceOffsets* n = nb[size_t(q)];
    if (!n || !hasVoid(*n)) continue;
    Ijk c = cell;
    c[q / 2] += (q & 1) ? 1 : -1;
    addCaps(geom, c, *n, pm, &bands);
  }
  if (!bands.empty()) {  // only the bands that meet the cell
    const Eigen::Vector3d c0 = cell.cast<double>();
    const auto [zl, zh] = zRange(geom, c0, c0 + Eigen::Vector3d::Ones());
    bands.erase(std::remove_if(bands.begin(), bands.end(),
                               [&](const auto& iv) { return iv.second <= zl || iv.first >= zh; }),
                bands.end());
  }
  // What the own void makes solid in its non-carvable face neighbours (not in the grid, so
  // no cell evaluates them): its perimeters across the face and its caps, in the whole
  // neighbour box (see "Non-carvable neighbours").
  Moments outside;
  if (own) {
    std::vector<std::pair<double, double>> own_bands;
    if (!pm.cura_caps) addCaps(geom, cell, off, pm, &own_bands);
    own_bands = merged(own_bands);
    for (int q = 0; q < 6; ++q) {
      if (nb[size_t(q)]) continue;
      const int a = q / 2;
      Ijk c = cell;
      c[a] += (q & 1) ? 1 : -1;
      const Eigen::Vector3d lo = c.cast<double>(), hi = lo + Eigen::Vector3d::Ones();
      const double t = std::clamp(pm.wall_lat - off[size_t(q)], 0.0, 1.0);
      Eigen::Vector3d slo = lo, shi = hi;  // the slab along the shared face
      if (q & 1) shi[a] = lo[a] + t;
      else slo[a] = hi[a] - t;
      if (t > 0.0) outside += boxMoments(geom, slo, shi, ref);
      for (const auto& [z1, z2] : own_bands) {
        outside += boxBandMoments(geom, lo, hi, z1, z2, ref);
        if (t > 0.0) outside -= boxBandMoments(geom, slo, shi, z1, z2, ref);
      }
    }
  }
  if (!any && bands.empty())
    return own ? removedMoments(geom, cell, off, pm, ref) - scaled(outside, k) - cura
               : Moments();
  const Moments whole = hollowBoxMoments(geom, cell, FaceOffsets{}, ref);
  const Moments bs = hollowBoxMoments(geom, cell, slab, ref);
  Moments solid = whole - bs;  // C - B_s
  Moments v;
  if (own) {
    FaceOffsets be;  // B_s n E
    for (int q = 0; q < 6; ++q)
      be[size_t(q)] = std::max(slab[size_t(q)], std::max(off[size_t(q)] - pm.wall_lat, 0.0));
    solid += hollowBoxMoments(geom, cell, be, ref);
    v = hollowBoxMoments(geom, cell, off, ref);
    // The caps are solid where the cell is otherwise infill: B_s \ E within the bands.
    for (const auto& [z1, z2] : merged(bands))
      solid += boxBandMoments(geom, lowCorner(cell, slab), highCorner(cell, slab), z1, z2, ref) -
               boxBandMoments(geom, lowCorner(cell, be), highCorner(cell, be), z1, z2, ref);
  } else {
    for (const auto& [z1, z2] : merged(bands))
      solid += boxBandMoments(geom, lowCorner(cell, slab), highCorner(cell, slab), z1, z2, ref);
  }
  return v - scaled(solid + outside, k) - cura;
}

Moments removedMoments(const LatticeGeometry& geom, const Ijk& cell, double tau,
                       const PrintModel& pm, const Eigen::Vector3d& ref) {
  return removedMoments(geom, cell, FaceOffsets{tau, tau, tau, tau, tau, tau}, pm, ref);
}

CellFactors cellFactors(double tau, const PrintModel& pm) {
  CellFactors c;
  const double w = std::max(0.0, 1.0 - 2.0 * tau);
  const double w2 = w * w;
  c.g3 = w2 * w;
  c.g5 = w2 * w2 * w;
  c.dg3 = -6.0 * w2;
  c.dg5 = -10.0 * w2 * w2;
  if (pm.solid()) return c;
  const double k = 1.0 - pm.infill;
  const bool beyond = tau > pm.wall_lat;
  const double big = beyond ? std::max(0.0, 1.0 - 2.0 * (tau - pm.wall_lat)) : 1.0;
  const double b2 = big * big;
  c.g3 -= k * b2 * big;
  c.g5 -= k * b2 * b2 * big;
  if (beyond) {
    c.dg3 += 6.0 * k * b2;
    c.dg5 += 10.0 * k * b2 * b2;
  }
  return c;
}

Moments removedMomentsDerivative(const LatticeGeometry& geom, const Ijk& cell, double tau,
                                 const PrintModel& pm, const Eigen::Vector3d& ref) {
  Moments d;
  if (!(tau < 0.5)) return d;
  const CellFactors f = cellFactors(tau, pm);
  const double det = std::abs(geom.det());
  const Eigen::Vector3d c = cellCentre(geom, cell) - ref;
  d.v = det * f.dg3;
  d.p = d.v * c;
  d.pp = d.v * c * c.transpose() + (det * f.dg5 / 12.0) * geom.A * geom.A.transpose();
  return d;
}

Moments removedMoments(const Structure& s, const PrintModel& pm, const Eigen::Vector3d& ref) {
  if (pm.solid()) return voidMoments(s, ref);
  Moments sum;
  if (!s.grid) return sum;
  const CellGrid& g = *s.grid;
  if (s.off.size() != g.size())
    throwError(ErrorCode::kInternal, "removedMoments: structure has " +
                                         std::to_string(s.off.size()) + " offsets for " +
                                         std::to_string(g.size()) + " cells");
  for (size_t n = 0; n < g.size(); ++n) {
    std::array<const FaceOffsets*, 6> nb{};
    for (int k = 0; k < 6; ++k) {
      Ijk c = g.cells[n];
      c[k / 2] += (k & 1) ? 1 : -1;
      const int32_t id = g.find(c);
      nb[size_t(k)] = id >= 0 ? &s.off[size_t(id)] : nullptr;
    }
    sum += removedMoments(g.geom, g.cells[n], s.off[n], nb, pm, ref);
  }
  return sum;
}

}  // namespace sfcarve
