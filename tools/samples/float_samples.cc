// The float samples of vdb_samples/ (docs/samples.md): each sinks as a solid PLA print and
// must be carved to float, upright, heel- and trim-free (carve --goal float).
#include "sample_shapes.h"

namespace samples {

namespace {

// (g) A toy boat: a hull 80 x 36 x 20 mm (edges rounded 6 mm, a flat bottom) and a cabin
// 22 x 16 x 14 mm standing 14 mm aft of the middle: trimmed by the stern.
Sample floatBoat() {
  Sample s;
  s.name = "float_boat";
  s.what =
      "toy boat: hull 80 x 36 x 20 mm (rounded 6 mm, flat bottom), cabin 22 x 16 x 14 mm "
      "14 mm aft of the middle";
  s.stand = false;
  s.kind = Kind::kFloat;
  const Vector3d hull_c(0.0, 0.0, 10.0), hull_h(40.0, 18.0, 10.0);
  const Vector3d cab_c(14.0, 0.0, 26.0), cab_h(11.0, 8.0, 8.0);
  s.sdf = [=](const Vector3d& p) {
    const double hull = roundedBox(p, hull_c, hull_h, 6.0);
    const double cabin = roundedBox(p, cab_c, cab_h, 2.0);
    return aboveGround(std::min(hull, cabin), p);
  };
  s.lo = Vector3d(-40.0, -18.0, 0.0);
  s.hi = Vector3d(40.0, 18.0, 34.0);
  return s;
}

// (h) A buoy: a vertical capsule r 12 mm, 40 mm between the cap centres, its lower cap cut
// flat 2 mm above its lowest point, and a 12 mm ball on a 4 mm thick mast on top: tall and
// narrow, so its ballast must stay low.
Sample floatBuoy() {
  Sample s;
  s.name = "float_buoy";
  s.what =
      "buoy: vertical capsule r 12 mm, 40 mm between cap centres, cut flat 2 mm above its "
      "lowest point, a mast r 2 mm with a ball r 6 mm on top";
  s.stand = false;
  s.kind = Kind::kFloat;
  const Vector3d a(0.0, 0.0, 10.0), b(0.0, 0.0, 50.0);
  const Vector3d m0(0.0, 0.0, 56.0), m1(0.0, 0.0, 68.0), ball(0.0, 0.0, 70.0);
  s.sdf = [=](const Vector3d& p) {
    const double body = capsule(p, a, b, 12.0);
    const double mast = capsule(p, m0, m1, 2.0);
    return aboveGround(std::min(std::min(body, mast), sphere(p, ball, 6.0)), p);
  };
  s.lo = Vector3d(-12.0, -12.0, 0.0);
  s.hi = Vector3d(12.0, 12.0, 76.0);
  return s;
}

}  // namespace

std::vector<Sample> floatSamples() { return {floatBoat(), floatBuoy()}; }

}  // namespace samples
