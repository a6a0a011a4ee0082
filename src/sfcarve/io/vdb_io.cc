#include "sfcarve/io/vdb_io.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "sfcarve/core/atomic_file.h"
#include "sfcarve/core/error.h"
#include "sfcarve/core/isolate.h"
#include "sfcarve/core/version.h"

namespace sfcarve {

openvdb::GridPtrVec readVdbGrids(const std::string& path, const std::string& name,
                                 const RunContext& run) {
  openvdb::initialize();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throwError(ErrorCode::kBadInput, "cannot read '" + path + "': no such file");
  if (std::filesystem::file_size(path, ec) == 0 || ec) throwError(ErrorCode::kBadInput, "cannot read '" + path + "': the file is empty");
  // OpenVDB crashes on some corrupt files (found by tools/fuzz): the whole file is read once in
  // a child first (a named read in the parent reads a part of what the child read).
  probeInChildProcess(path, "the .vdb file", [&] {
    openvdb::io::File f(path);
    f.open(false);
    f.getGrids();
  }, 120, run);
  try {
    openvdb::io::File f(path);
    f.open(false);
    openvdb::GridPtrVec out;
    if (name.empty()) {
      out = *f.getGrids();
    } else if (f.hasGrid(name)) {
      out.push_back(f.readGrid(name));
    }
    f.close();
    return out;
  } catch (const std::exception& e) {
    throwError(ErrorCode::kBadInput, "cannot read '" + path + "' as a .vdb file: " + e.what());
  }
}

openvdb::FloatGrid::Ptr readLevelSet(const std::string& path, const std::string& name,
                                     const RunContext& run) {
  const openvdb::GridPtrVec grids = readVdbGrids(path, "", run);
  for (const auto& base : grids) {
    if (!name.empty() && base->getName() != name) continue;
    auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
    if (!g) {
      if (!name.empty())
        throwError(ErrorCode::kBadInput, "grid '" + name + "' in '" + path + "' is not a float grid (it is " + base->valueType() + ")");
      continue;
    }
    if (g->getGridClass() == openvdb::GRID_LEVEL_SET) {
      if (!g->transform().isLinear() || !g->hasUniformVoxels())
        throwError(ErrorCode::kBadInput, "level set '" + g->getName() + "' in '" + path + "' has non-uniform voxels");
      return g;
    }
    if (!name.empty())
      throwError(ErrorCode::kBadInput, "grid '" + name + "' in '" + path + "' is not a level set (class " +
                 openvdb::GridBase::gridClassToString(g->getGridClass()) + ")");
  }
  if (!name.empty()) throwError(ErrorCode::kBadInput, "no grid named '" + name + "' in '" + path + "'");
  throwError(ErrorCode::kBadInput, "'" + path + "' holds no level-set float grid");
}

openvdb::math::Transform::Ptr latticeTransform(const LatticeGeometry& g, int n, double off) {
  // OpenVDB uses row vectors: world = index * M. Rows 0..2 of the 3x3 part are the images of
  // the index axes: a_k / n. The translation row maps index 0 to origin + A * off/n.
  openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = g.A(c, r) / n;
  const Eigen::Vector3d t = g.origin + g.A * Eigen::Vector3d::Constant(off / n);
  m(3, 0) = t.x();
  m(3, 1) = t.y();
  m(3, 2) = t.z();
  return openvdb::math::Transform::createLinearTransform(m);
}

void addLatticeMetadata(openvdb::MetaMap& meta, const LatticeGeometry& geom,
                        const Eigen::Vector3d& origin_mm) {
  LatticeGeometry g = geom;
  g.origin = toInputFrame(g.origin, origin_mm);
  meta.insertMeta("sfcarve_version", openvdb::StringMetadata(kVersion));
  meta.insertMeta("units", openvdb::StringMetadata("mm"));
  meta.insertMeta("alpha_deg", openvdb::DoubleMetadata(g.alpha_deg));
  meta.insertMeta("cell_mm", openvdb::DoubleMetadata(g.edge_mm));
  meta.insertMeta("lattice_origin_mm", openvdb::Vec3DMetadata(openvdb::Vec3d(g.origin.x(), g.origin.y(), g.origin.z())));
  for (int k = 0; k < 3; ++k)
    meta.insertMeta("lattice_a" + std::to_string(k + 1) + "_mm",
                    openvdb::Vec3DMetadata(openvdb::Vec3d(g.A(0, k), g.A(1, k), g.A(2, k))));
}

openvdb::GridBase::Ptr inInputFrame(const openvdb::GridBase::Ptr& grid,
                                    const Eigen::Vector3d& origin_mm) {
  if (!grid || origin_mm.isZero()) return grid;
  openvdb::GridBase::Ptr out = grid->copyGrid();
  openvdb::math::Transform::Ptr xf = grid->transform().copy();
  xf->postTranslate(openvdb::Vec3d(origin_mm.x(), origin_mm.y(), origin_mm.z()));
  out->setTransform(xf);
  return out;
}

openvdb::FloatGrid::Ptr makeCellsGrid(const Structure& s, const Eigen::Vector3d& origin_mm) {
  auto grid = openvdb::FloatGrid::create(0.5f);
  grid->setName("cells");
  LatticeGeometry g = s.grid->geom;
  g.origin = toInputFrame(g.origin, origin_mm);
  grid->setTransform(latticeTransform(g, 1, 0.5));
  grid->setGridClass(openvdb::GRID_UNKNOWN);
  auto acc = grid->getAccessor();
  for (size_t n = 0; n < s.grid->size(); ++n) {
    const Ijk& c = s.grid->cells[n];
    double sum = 0;
    for (double v : s.off[n]) sum += v;
    acc.setValueOn(openvdb::Coord(c.x(), c.y(), c.z()), float(sum / 6.0));
  }
  addLatticeMetadata(*grid, s.grid->geom, origin_mm);
  grid->insertMeta("value", openvdb::StringMetadata("mean wall offset tau, lattice units (0.5 = solid)"));
  grid->insertMeta("index_to_world", openvdb::StringMetadata("origin + A*(index + 0.5): the cell centre"));
  return grid;
}

// OpenVDB writes a random UUID into every file header (36 ASCII characters at byte 21:
// magic 8, file version 4, library version 4+4, has-grid-offsets 1). Replace it by a UUID
// derived from the file's other bytes (FNV-1a), so the same grids give the same bytes.
static void makeUuidDeterministic(const std::string& file) {
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  if (!f) return;
  // One read of the whole file (an istreambuf_iterator copy cost about 0.8 s at 167 MB).
  f.seekg(0, std::ios::end);
  const std::streamoff size = f.tellg();
  if (size <= 0) return;
  std::string bytes(size_t(size), '\0');
  f.seekg(0);
  if (!f.read(&bytes[0], size)) return;
  constexpr size_t kAt = 21, kLen = 36;
  if (bytes.size() < kAt + kLen) return;
  const std::string old = bytes.substr(kAt, kLen);
  if (old[8] != '-' || old[13] != '-' || old[18] != '-' || old[23] != '-') return;
  uint64_t h1 = 1469598103934665603ull, h2 = 1099511628211ull ^ 0x9e3779b97f4a7c15ull;
  for (size_t i = 0; i < bytes.size(); ++i) {
    if (i >= kAt && i < kAt + kLen) continue;
    const auto b = static_cast<unsigned char>(bytes[i]);
    h1 = (h1 ^ b) * 1099511628211ull;
    h2 = (h2 ^ b) * 0x100000001b3ull + 0x7f;
  }
  char buf[40];
  std::snprintf(buf, sizeof buf, "%08x-%04x-%04x-%04x-%012llx", unsigned(h1 >> 32),
                unsigned((h1 >> 16) & 0xffff), unsigned(h1 & 0xffff), unsigned(h2 >> 48),
                static_cast<unsigned long long>(h2 & 0xffffffffffffull));
  f.seekp(kAt);
  f.write(buf, kLen);
}

void writeVdb(const std::string& path, const openvdb::GridPtrVec& grids, const openvdb::MetaMap& meta,
              const RunContext& run) {
  openvdb::initialize();
  writeAtomically(path, [&](const std::string& tmp) {
    try {
      openvdb::io::File f(tmp);
      f.write(grids, meta);
      f.close();
      makeUuidDeterministic(tmp);
    } catch (const std::exception& e) {
      throwError(ErrorCode::kIo, "cannot write '" + path + "': " + e.what());
    }
  }, run);
}

}  // namespace sfcarve
