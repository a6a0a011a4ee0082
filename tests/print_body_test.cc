// The uncarved print (print_body.h) of a box, against the slicer's layers computed by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "sfcarve/geometry/body.h"
#include "sfcarve/print/print_body.h"
#include "sfcarve/print/print_model.h"
#include "sfcarve/model/shell.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {

TEST(PrintBody, BoxHasPerimeterRingsAndFullSkins) {
  const double L = 20.0, H = 12.0;  // 40 layers of 0.3 mm
  const TriMesh box = testing::makeBox(Eigen::Vector3d(-3, 5, 0), Eigen::Vector3d(-3 + L, 5 + L, H));
  ShellOptions so;
  so.voxel_mm = 0.2;
  so.shell_mm = 1.5;
  const ShellResult sh = buildShell(box, true, so);
  const Moments body = meshMoments(box);
  PrintBodyOptions po;
  po.print = prusaSlicerDefaults(0.2);
  po.ground_z = 0.0;
  const PrintBodyResult r = printBody(body, *sh.surface, po);
  const double h = 0.3, p = perimeterThicknessMm(po.print);
  EXPECT_GE(r.layers, 40);  // up to the top of the narrow band
  // 3 + 3 skin layers are solid over the whole square; the 34 others have a ring of width p.
  const double ring = L * L - (L - 2 * p) * (L - 2 * p);
  const double skins = 6 * h * L * L, perim = 34 * h * ring;
  EXPECT_NEAR(r.solid_layer.v, skins + perim, 0.02 * (skins + perim));
  EXPECT_NEAR(r.perimeters.v, 40 * h * ring, 0.02 * 40 * h * ring);
  // Symmetric: the solid layer's centre is the box centre.
  EXPECT_LT((r.solid_layer.centreOfMass() - Eigen::Vector3d(-3 + L / 2, 5 + L / 2, H / 2)).norm(), 0.05);
  // B_f = f body + (1 - f) S.
  EXPECT_NEAR(r.base.v, 0.2 * body.v + 0.8 * r.solid_layer.v, 1e-9 * body.v);
  EXPECT_LT((r.base.p - (0.2 * body.p + 0.8 * r.solid_layer.p)).norm(), 1e-9 * body.p.norm());

  // Fewer perimeters, thinner ring; no skins, only rings.
  po.print.perimeters = 1;
  po.print.top_solid_layers = po.print.bottom_solid_layers = 0;
  const PrintBodyResult r1 = printBody(body, *sh.surface, po);
  const double p1 = perimeterThicknessMm(po.print);
  const double ring1 = L * L - (L - 2 * p1) * (L - 2 * p1);
  EXPECT_NEAR(r1.solid_layer.v, 40 * h * ring1, 0.03 * 40 * h * ring1);
  EXPECT_NEAR(r1.perimeters.v, r1.solid_layer.v, 1e-9);
}

}  // namespace
}  // namespace sfcarve
