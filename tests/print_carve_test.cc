// Carving for the print as sliced (print_model.h) on a small leaning model: optimising under the
// sparse-infill model beats the solid-model optimum evaluated under that model.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "sfcarve/geometry/body.h"
#include "sfcarve/carve/carve.h"
#include "sfcarve/print/print_body.h"
#include "sfcarve/print/print_model.h"
#include "sfcarve/lattice/support.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {
namespace fs = std::filesystem;

// A leaning parallelepiped: base [0,20]^2 at z = 0, top shifted by `shift` mm in x at height h.
fs::path writeLean(double shift, double h) {
  const fs::path d = fs::temp_directory_path() / "sfcarve_print_carve_test";
  fs::create_directories(d);
  const fs::path p = d / "lean.obj";
  testing::writeLeaningBlockObj(p, shift, h);
  return p;
}

TEST(PrintCarve, InfillModelBeatsTheSolidOptimumUnderTheInfillModel) {
  const PrintSettings ps = prusaSlicerDefaults(0.2);
  PrepareOptions po;
  po.lattice.cell_mm = 3.0;
  po.shell.shell_mm = minShellForPrintMm(ps);
  const PrepareResult model = prepare(writeLean(16.0, 30.0).string(), po);
  ASSERT_GT(model.lattice.grid->size(), 50u);

  CarveOptions solid;
  solid.voids.samples_per_cell = 4;
  CarveOptions sparse = solid;
  sparse.print = ps;
  const CarveResult rs = carve(model, solid);
  const CarveResult ri = carve(model, sparse);
  EXPECT_TRUE(isSupportFree(ri.structure));
  EXPECT_FALSE(ri.print_model.solid());
  EXPECT_TRUE(rs.print_model.solid());

  // The solid optimum, printed with 20 % infill: uncarved print minus its removed moments.
  PrintBodyOptions pbo;
  pbo.print = ps;
  pbo.ground_z = rs.contact.ground_z;
  const PrintBodyResult pb = printBody(model.body, *model.shell.surface, pbo);
  const PrintModel pm = PrintModel::make(ps, model.lattice.grid->geom);
  const Moments solid_printed = pb.base - removedMoments(rs.structure, pm);
  const double d_solid = (solid_printed.centreOfMass().head<2>() - rs.target).norm();
  const double d_input = (pb.base.centreOfMass().head<2>() - ri.target).norm();
  // The infill carve's prediction is that model too, and it moves the com further.
  EXPECT_NEAR(ri.predicted.v, (pb.base - removedMoments(ri.structure, pm)).v, 1e-6 * pb.base.v);
  EXPECT_NEAR(ri.input.distance_mm, d_input, 1e-9);
  std::printf("uncarved print %.3f mm, solid carve printed %.3f mm, infill carve %.3f mm\n", d_input,
              d_solid, ri.dithered.distance_mm);
  EXPECT_LT(ri.dithered.distance_mm, d_solid - 0.1)
      << "infill carve " << ri.dithered.distance_mm << " mm, solid carve printed " << d_solid
      << " mm, uncarved print " << d_input << " mm";
  EXPECT_LT(ri.dithered.distance_mm, d_input);
}

}  // namespace
}  // namespace sfcarve
