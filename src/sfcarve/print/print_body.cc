#include "sfcarve/print/print_body.h"

#include <openvdb/tools/Interpolation.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "sfcarve/core/error.h"
#include "sfcarve/lattice/integrals.h"
#include "sfcarve/print/print_model.h"

namespace sfcarve {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// 1-D squared distance transform (Felzenszwalb & Huttenlocher): d[i] = min_j (i-j)^2 + f[j].
void distance1d(const std::vector<double>& f, std::vector<double>* d, std::vector<int>* v,
                std::vector<double>* z) {
  const int n = int(f.size());
  int k = -1;  // index of the rightmost parabola of the lower envelope
  for (int q = 0; q < n; ++q) {
    if (f[size_t(q)] == kInf) continue;  // no parabola
    if (k < 0) {
      k = 0;
      (*v)[0] = q;
      (*z)[0] = -kInf;
      (*z)[1] = kInf;
      continue;
    }
    double s;
    for (;;) {  // terminates: z[0] = -inf
      const int p = (*v)[size_t(k)];
      s = ((f[size_t(q)] + double(q) * q) - (f[size_t(p)] + double(p) * p)) / (2.0 * (q - p));
      if (s > (*z)[size_t(k)]) break;
      --k;
    }
    ++k;
    (*v)[size_t(k)] = q;
    (*z)[size_t(k)] = s;
    (*z)[size_t(k) + 1] = kInf;
  }
  if (k < 0) {
    std::fill(d->begin(), d->end(), kInf);
    return;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while ((*z)[size_t(k) + 1] < q) ++k;
    const int p = (*v)[size_t(k)];
    (*d)[size_t(q)] = double(q - p) * (q - p) + f[size_t(p)];
  }
}

// Squared distance (in samples) from every sample of an nx x ny layer to the nearest sample
// with outside[i] != 0. Samples beyond the border count as outside.
std::vector<double> squaredDistanceToOutside(const std::vector<uint8_t>& outside, int nx, int ny) {
  // Pad by one outside sample on every side.
  const int px = nx + 2, py = ny + 2;
  std::vector<double> g(size_t(px) * py, 0.0);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      g[size_t(j + 1) * px + size_t(i + 1)] = outside[size_t(j) * nx + size_t(i)] ? 0.0 : kInf;
  const int m = std::max(px, py);
  std::vector<double> f(static_cast<size_t>(m)), d(static_cast<size_t>(m));
  std::vector<int> v(static_cast<size_t>(m));
  std::vector<double> z(static_cast<size_t>(m) + 1);
  for (int j = 0; j < py; ++j) {  // rows
    f.resize(size_t(px));
    d.resize(size_t(px));
    for (int i = 0; i < px; ++i) f[size_t(i)] = g[size_t(j) * px + size_t(i)];
    distance1d(f, &d, &v, &z);
    for (int i = 0; i < px; ++i) g[size_t(j) * px + size_t(i)] = d[size_t(i)];
  }
  f.resize(size_t(py));
  d.resize(size_t(py));
  for (int i = 0; i < px; ++i) {  // columns
    for (int j = 0; j < py; ++j) f[size_t(j)] = g[size_t(j) * px + size_t(i)];
    distance1d(f, &d, &v, &z);
    for (int j = 0; j < py; ++j) g[size_t(j) * px + size_t(i)] = d[size_t(j)];
  }
  std::vector<double> out(size_t(nx) * ny);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) out[size_t(j) * nx + size_t(i)] = g[size_t(j + 1) * px + size_t(i + 1)];
  return out;
}

}  // namespace

bool PrintBodyOptions::IsValid(std::string* error) const {
  if (!print.IsValid(error)) return false;
  if (!std::isfinite(ground_z)) {
    if (error) *error = "print body: ground_z must be finite";
    return false;
  }
  if (!(sample_mm >= 0.0) || !std::isfinite(sample_mm)) {
    if (error) *error = "print body: sample_mm must be >= 0";
    return false;
  }
  return true;
}

PrintBodyResult printBody(const Moments& body, const openvdb::FloatGrid& surface,
                          const PrintBodyOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (!o.IsValid(&why)) throwError(ErrorCode::kBadOptions, why);
  PrintBodyResult r;
  const PrintSettings& ps = o.print;
  const double p = perimeterThicknessMm(ps);
  const double s = o.sample_mm > 0.0 ? o.sample_mm : std::min(0.2, std::max(p, 1e-3) / 6.0);
  const double h = ps.layer_height_mm;
  r.sample_mm = s;

  const openvdb::CoordBBox ib = surface.evalActiveVoxelBoundingBox();
  const openvdb::Vec3d wlo = surface.indexToWorld(ib.min().asVec3d());
  const openvdb::Vec3d whi = surface.indexToWorld(ib.max().asVec3d());
  const double x0 = wlo.x() - s, y0 = wlo.y() - s;
  const int nx = int(std::ceil((whi.x() - wlo.x()) / s)) + 3;
  const int ny = int(std::ceil((whi.y() - wlo.y()) / s)) + 3;
  const int nl = std::max(1, int(std::ceil((whi.z() - o.ground_z) / h)) + 1);
  r.layers = nl;
  const size_t per_layer = size_t(nx) * size_t(ny);

  // Inside masks of every layer, sampled at the layer middles.
  std::vector<uint8_t> inside(per_layer * size_t(nl), 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, nl, 1), [&](const tbb::blocked_range<int>& rg) {
    openvdb::FloatGrid::ConstAccessor acc = surface.getConstAccessor();
    openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler>
        sampler(acc, surface.transform());
    for (int k = rg.begin(); k < rg.end(); ++k) {
      const double z = o.ground_z + (k + 0.5) * h;
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const openvdb::Vec3d w(x0 + (i + 0.5) * s, y0 + (j + 0.5) * s, z);
          inside[size_t(k) * per_layer + size_t(j) * nx + size_t(i)] = sampler.wsSample(w) < 0.0f;
        }
    }
  });

  // Per layer: moments of the solid samples about a reference, summed in layer order.
  const Eigen::Vector3d ref = body.v > 0.0 ? body.centreOfMass() : Eigen::Vector3d::Zero();
  std::vector<Moments> layer_solid(static_cast<size_t>(nl)), layer_perim(static_cast<size_t>(nl));
  const double thr = (p + 0.5 * s) / s, thr2 = thr * thr;
  const int top = ps.top_solid_layers, bottom = ps.bottom_solid_layers;
  tbb::parallel_for(tbb::blocked_range<int>(0, nl, 1), [&](const tbb::blocked_range<int>& rg) {
    std::vector<uint8_t> outside(per_layer);
    for (int k = rg.begin(); k < rg.end(); ++k) {
      const uint8_t* in = &inside[size_t(k) * per_layer];
      for (size_t q = 0; q < per_layer; ++q) outside[q] = !in[q];
      const std::vector<double> d2 = p > 0.0 ? squaredDistanceToOutside(outside, nx, ny)
                                             : std::vector<double>(per_layer, kInf);
      Moments sol, per;
      const double z = o.ground_z + (k + 0.5) * h - ref.z();
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const size_t q = size_t(j) * nx + size_t(i);
          if (!in[q]) continue;
          const bool perim = d2[q] < thr2;
          bool skin = false;
          for (int t = 1; t <= top && !skin; ++t)
            skin = k + t >= nl || !inside[size_t(k + t) * per_layer + q];
          for (int t = 1; t <= bottom && !skin; ++t)
            skin = k - t < 0 || !inside[size_t(k - t) * per_layer + q];
          if (!perim && !skin) continue;
          const Eigen::Vector3d c(x0 + (i + 0.5) * s - ref.x(), y0 + (j + 0.5) * s - ref.y(), z);
          Moments m;
          m.v = 1.0;
          m.p = c;
          m.pp = c * c.transpose();
          sol += m;
          if (perim) per += m;
        }
      layer_solid[size_t(k)] = sol;
      layer_perim[size_t(k)] = per;
    }
  });
  const double dv = s * s * h;
  const Eigen::Matrix3d own = Eigen::Vector3d(s * s, s * s, h * h).asDiagonal() * (1.0 / 12.0);
  auto scaled = [&](Moments m) {  // unit-weight sample sums -> moments of the sample boxes
    m.pp = dv * (m.pp + m.v * own);
    m.p *= dv;
    m.v *= dv;
    return shiftMoments(m, ref, Eigen::Vector3d::Zero());
  };
  Moments sol, per;
  for (int k = 0; k < nl; ++k) {
    sol += layer_solid[size_t(k)];
    per += layer_perim[size_t(k)];
  }
  r.solid_layer = scaled(sol);
  r.perimeters = scaled(per);
  const double f = ps.infill_fraction;
  Moments a = body, b = r.solid_layer;
  a.v *= f;
  a.p *= f;
  a.pp *= f;
  b.v *= 1.0 - f;
  b.p *= 1.0 - f;
  b.pp *= 1.0 - f;
  r.base = a + b;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace sfcarve
