// grid_facts OUTDIR/NAME.json : facts about a carve's .vdb computed on the C++ (OpenVDB) side,
// printed as JSON, for tests/blender/check_inspect.py to compare with what Blender reads.
//
//   counts.{shell,cells,voids}  active voxel counts (openvdb activeVoxelCount)
//   void_point_mm   world centre of the voids voxel with the lowest value (deepest inside a
//                   void, first in iteration order on ties), computed from the file's lattice
//                   metadata as origin + A (v + 1/2) / N (voids.h), N = the report's
//                   mesh.grid_samples_per_cell; NOT through the grid's stored transform
//   void_value      that voxel's value (samples, < 0)
//   wall_point_mm   world centre origin + A (c + 1/2) of the solid cell (cells value 0.5)
//                   nearest to void_point_mm: material, no void there
//   cells_index / void_voxel  the integer coordinates behind the two points
#include <openvdb/openvdb.h>

#include <Eigen/Core>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: grid_facts OUTDIR/NAME.json\n");
    return 2;
  }
  const std::string report = argv[1];
  std::ifstream jf(report);
  if (!jf) {
    std::fprintf(stderr, "grid_facts: cannot read %s\n", report.c_str());
    return 2;
  }
  const nlohmann::json rep = nlohmann::json::parse(jf);
  // The voids grid's N: mesh.grid_samples_per_cell (fewer than options.samples_per_cell when
  // colours were meshed coarse, voids.h), else options.samples_per_cell.
  const auto& mesh = rep.at("mesh");
  const int n = mesh.contains("grid_samples_per_cell") && mesh.at("grid_samples_per_cell") > 0
                    ? mesh.at("grid_samples_per_cell").get<int>()
                    : rep.at("options").at("samples_per_cell").get<int>();
  const std::string vdb = report.substr(0, report.size() - 5) + ".vdb";
  openvdb::initialize();
  openvdb::io::File f(vdb);
  f.open(false);
  openvdb::MetaMap::Ptr meta = f.getMetadata();
  nlohmann::ordered_json out;
  openvdb::FloatGrid::Ptr voids, cells;
  for (const char* name : {"shell", "cells", "voids"}) {
    auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(f.readGrid(name));
    if (!g) {
      std::fprintf(stderr, "grid_facts: no float grid %s in %s\n", name, vdb.c_str());
      return 1;
    }
    out["counts"][name] = g->activeVoxelCount();
    if (std::string(name) == "voids") voids = g;
    if (std::string(name) == "cells") cells = g;
  }
  f.close();
  auto v3 = [&](const std::string& key) {
    const auto v = meta->metaValue<openvdb::Vec3d>(key);
    return Eigen::Vector3d(v.x(), v.y(), v.z());
  };
  const Eigen::Vector3d origin = v3("lattice_origin_mm");
  Eigen::Matrix3d a;
  a.col(0) = v3("lattice_a1_mm");
  a.col(1) = v3("lattice_a2_mm");
  a.col(2) = v3("lattice_a3_mm");

  float best = std::numeric_limits<float>::max();
  openvdb::Coord bv;
  for (auto it = voids->cbeginValueOn(); it; ++it)
    if (*it < best) {
      best = *it;
      bv = it.getCoord();
    }
  if (!(best < 0.0f)) {
    std::fprintf(stderr, "grid_facts: the voids grid has no voxel inside a void\n");
    return 1;
  }
  const Eigen::Vector3d vp =
      origin + a * (Eigen::Vector3d(bv.x(), bv.y(), bv.z()) + Eigen::Vector3d::Constant(0.5)) / n;
  double dmin = std::numeric_limits<double>::max();
  Eigen::Vector3d wp = Eigen::Vector3d::Zero();
  openvdb::Coord wc;
  for (auto it = cells->cbeginValueOn(); it; ++it) {
    if (*it < 0.5f) continue;
    const openvdb::Coord c = it.getCoord();
    const Eigen::Vector3d p =
        origin + a * (Eigen::Vector3d(c.x(), c.y(), c.z()) + Eigen::Vector3d::Constant(0.5));
    if ((p - vp).norm() < dmin) {
      dmin = (p - vp).norm();
      wp = p;
      wc = c;
    }
  }
  if (dmin == std::numeric_limits<double>::max()) {
    std::fprintf(stderr, "grid_facts: no solid cell\n");
    return 1;
  }
  out["void_point_mm"] = {vp.x(), vp.y(), vp.z()};
  out["void_voxel"] = {bv.x(), bv.y(), bv.z()};
  out["void_value"] = best;
  out["wall_point_mm"] = {wp.x(), wp.y(), wp.z()};
  out["cells_index"] = {wc.x(), wc.y(), wc.z()};
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
