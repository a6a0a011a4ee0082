#include "sfcarve/print/print_model.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "sfcarve/core/error.h"
#include "sfcarve/lattice/integrals.h"

namespace sfcarve {

namespace {

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

[[noreturn]] void badValue(const std::string& path, const std::string& key,
                           const std::string& value) {
  throwError(ErrorCode::kBadInput,
             "slicer config '" + path + "': cannot read " + key + " = '" + value + "'");
}

double number(const std::string& path, const std::string& key, const std::string& value) {
  std::istringstream in(value);
  double x = 0.0;
  if (!(in >> x) || !(in >> std::ws).eof() || !std::isfinite(x)) badValue(path, key, value);
  return x;
}

int integer(const std::string& path, const std::string& key, const std::string& value) {
  const double x = number(path, key, value);
  if (x != std::floor(x) || std::abs(x) > 1e6) badValue(path, key, value);
  return int(x);
}

// A PrusaSlicer width: "0" = default (returns 0), "0.45" mm, "112.5%" of the layer height.
double width(const std::string& path, const std::string& key, const std::string& value,
             double layer_height) {
  if (!value.empty() && value.back() == '%')
    return number(path, key, value.substr(0, value.size() - 1)) / 100.0 * layer_height;
  return number(path, key, value);
}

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

}  // namespace

PrintSettings prusaSlicerDefaults(double infill_fraction) {
  PrintSettings ps;
  ps.infill_fraction = infill_fraction;
  ps.perimeters = 3;
  ps.extrusion_width_mm = 0.45;
  ps.top_solid_layers = 3;
  ps.bottom_solid_layers = 3;
  ps.layer_height_mm = 0.3;
  ps.fill_pattern = infill_fraction < 1.0 ? "stars" : "rectilinear";
  return ps;
}

void readSlicerConfig(const std::string& path, PrintSettings* ps) {
  std::ifstream f(path);
  if (!f) throwError(ErrorCode::kBadInput, "cannot read slicer config '" + path + "'");
  std::string line, perimeter_width, general_width;
  while (std::getline(f, line)) {
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#' || t[0] == ';' || t[0] == '[') continue;
    const size_t eq = t.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = trim(t.substr(0, eq)), value = trim(t.substr(eq + 1));
    if (key == "fill_density") {
      const bool pct = !value.empty() && value.back() == '%';
      const double x = number(path, key, pct ? value.substr(0, value.size() - 1) : value);
      ps->infill_fraction = pct ? x / 100.0 : x;
    } else if (key == "perimeters") {
      ps->perimeters = integer(path, key, value);
    } else if (key == "top_solid_layers") {
      ps->top_solid_layers = integer(path, key, value);
    } else if (key == "bottom_solid_layers") {
      ps->bottom_solid_layers = integer(path, key, value);
    } else if (key == "layer_height") {
      ps->layer_height_mm = number(path, key, value);
    } else if (key == "fill_pattern") {
      ps->fill_pattern = value;
    } else if (key == "perimeter_extrusion_width") {
      perimeter_width = value;
    } else if (key == "extrusion_width") {
      general_width = value;
    }
  }
  // PrusaSlicer: perimeter_extrusion_width, else extrusion_width, else 1.125 x nozzle (the
  // value already in *ps). Percentages are of the layer height.
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"perimeter_extrusion_width",
                                                                       perimeter_width},
                                   {"extrusion_width", general_width}}) {
    if (value.empty()) continue;
    const double w = width(path, key, value, ps->layer_height_mm);
    if (w < 0.0) badValue(path, key, value);
    if (w > 0.0) {
      ps->extrusion_width_mm = w;
      break;
    }
  }
}

double perimeterThicknessMm(const PrintSettings& ps) {
  const double h = ps.layer_height_mm, w = ps.extrusion_width_mm;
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
  if (own) addCaps(geom, cell, off, pm, &bands);
  for (int q = 0; q < 6; ++q) {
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
    addCaps(geom, cell, off, pm, &own_bands);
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
    return own ? removedMoments(geom, cell, off, pm, ref) - scaled(outside, 1.0 - pm.infill)
               : Moments();
  const double k = 1.0 - pm.infill;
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
  return v - scaled(solid + outside, k);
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
