// .vdb round trip, metadata, deterministic bytes, and level-set input errors.
#include <gtest/gtest.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "sfcarve/core/error.h"
#include "sfcarve/io/vdb_io.h"

namespace sfcarve {
namespace {
namespace fs = std::filesystem;

std::string tmpPath(const std::string& name) {
  return (fs::temp_directory_path() / ("sfcarve_vdb_test_" + name)).string();
}
std::string slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

std::shared_ptr<CellGrid> smallGrid() {
  auto g = std::make_shared<CellGrid>();
  g->geom = LatticeGeometry::make(2.0, 30.0, Eigen::Vector3d(1, 2, 3));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j) g->cells.emplace_back(i, j, i + j);
  g->rebuildLookup();
  return g;
}

TEST(VdbIo, LatticeTransformMapsIndexToLattice) {
  const auto g = LatticeGeometry::make(2.0, 30.0, Eigen::Vector3d(1, 2, 3));
  auto xf = latticeTransform(g, 4);
  const openvdb::Vec3d w = xf->indexToWorld(openvdb::Vec3d(4, 0, 0));
  const Eigen::Vector3d expect = g.origin + g.A.col(0);
  EXPECT_NEAR(w.x(), expect.x(), 1e-12);
  EXPECT_NEAR(w.y(), expect.y(), 1e-12);
  EXPECT_NEAR(w.z(), expect.z(), 1e-12);
  const openvdb::Vec3d w2 = xf->indexToWorld(openvdb::Vec3d(0, 8, 4));
  const Eigen::Vector3d e2 = g.toWorld(Eigen::Vector3d(0, 2, 1));
  EXPECT_NEAR((Eigen::Vector3d(w2.x(), w2.y(), w2.z()) - e2).norm(), 0.0, 1e-12);
}

TEST(VdbIo, RoundTripWithMetadataAndDeterministicBytes) {
  openvdb::initialize();
  auto grid = smallGrid();
  Structure s = Structure::uniform(grid, 0.5);
  s.setUniform(2, 0.125);
  auto shell = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(5.0f, openvdb::Vec3f(0), 0.5f);
  shell->setName("shell");
  openvdb::GridPtrVec grids{shell, makeCellsGrid(s)};
  openvdb::MetaMap meta;
  addLatticeMetadata(meta, grid->geom);
  const std::string a = tmpPath("a.vdb"), b = tmpPath("b.vdb");
  writeVdb(a, grids, meta);
  writeVdb(b, grids, meta);
  EXPECT_EQ(slurp(a), slurp(b)) << "same grids must give the same bytes";

  openvdb::io::File f(a);
  f.open();
  auto cells = openvdb::gridPtrCast<openvdb::FloatGrid>(f.readGrid("cells"));
  ASSERT_TRUE(cells);
  EXPECT_EQ(cells->activeVoxelCount(), openvdb::Index64(grid->size()));
  const Ijk c2 = grid->cells[2];
  EXPECT_FLOAT_EQ(cells->tree().getValue(openvdb::Coord(c2.x(), c2.y(), c2.z())), 0.125f);
  EXPECT_DOUBLE_EQ(cells->metaValue<double>("cell_mm"), 2.0);
  EXPECT_DOUBLE_EQ(cells->metaValue<double>("alpha_deg"), 30.0);
  // The cell grid's index (i,j,k) maps to the world centre of cell (i,j,k).
  const openvdb::Vec3d w = cells->transform().indexToWorld(openvdb::Coord(c2.x(), c2.y(), c2.z()));
  const Eigen::Vector3d centre = grid->geom.toWorld(c2.cast<double>() + Eigen::Vector3d::Constant(0.5));
  EXPECT_NEAR((Eigen::Vector3d(w.x(), w.y(), w.z()) - centre).norm(), 0.0, 1e-9);
  auto fm = f.getMetadata();
  EXPECT_EQ(fm->metaValue<std::string>("units"), "mm");
  f.close();
  // The level set reads back through readLevelSet, by default and by name.
  EXPECT_EQ(readLevelSet(a)->getName(), "shell");
  EXPECT_EQ(readLevelSet(a, "shell")->activeVoxelCount(), shell->activeVoxelCount());
  EXPECT_THROW(readLevelSet(a, "cells"), Error);    // not a level set
  EXPECT_THROW(readLevelSet(a, "nothere"), Error);  // no such grid
  fs::remove(a);
  fs::remove(b);
}

TEST(VdbIo, BadInputsAreErrors) {
  openvdb::initialize();
  EXPECT_THROW(readLevelSet(tmpPath("missing.vdb")), Error);
  const std::string empty = tmpPath("empty.vdb");
  std::ofstream(empty).close();
  EXPECT_THROW(readLevelSet(empty), Error);
  const std::string junk = tmpPath("junk.vdb");
  std::ofstream(junk) << "this is not a vdb file\n";
  EXPECT_THROW(readLevelSet(junk), Error);
  // A fog volume only: no level set.
  auto fog = openvdb::FloatGrid::create(0.0f);
  fog->setName("density");
  fog->setGridClass(openvdb::GRID_FOG_VOLUME);
  fog->tree().setValue(openvdb::Coord(1, 2, 3), 1.0f);
  const std::string fogp = tmpPath("fog.vdb");
  writeVdb(fogp, {fog}, openvdb::MetaMap());
  try {
    readLevelSet(fogp);
    FAIL() << "a fog volume was accepted as a level set";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("level-set"), std::string::npos) << e.what();
  }
  EXPECT_THROW(writeVdb("/nonexistent-dir/x.vdb", {fog}, openvdb::MetaMap()), Error);
  EXPECT_FALSE(fs::exists("/nonexistent-dir/x.vdb"));
  for (auto& p : {empty, junk, fogp}) fs::remove(p);
}

}  // namespace
}  // namespace sfcarve
