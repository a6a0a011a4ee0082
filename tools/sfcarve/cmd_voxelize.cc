// sfcarve voxelize IN -o OUT.vdb : shell level set + carvable lattice cells, for inspection.
#include <cstdio>
#include <iostream>

#include "cli_common.h"
#include "cli_run.h"
#include "model_options.h"
#include "sfcarve/core/atomic_file.h"
#include "sfcarve/core/error.h"
#include "sfcarve/lattice/structure.h"
#include "sfcarve/io/vdb_io.h"

namespace sfcarve::cli {

int runVoxelize(int argc, char** argv, RunContext& run) {
  ModelFlags f;
  std::string in, out;
  po::options_description main(
      std::string("usage: sfcarve voxelize IN -o OUT.vdb [options]\n\n"
                  "Builds the shell level set and classifies the rhombohedral lattice.\n"
                  "IN: .obj .stl .ply .off mesh, or a .vdb level set. Writes grids `shell`\n"
                  "(eroded-interior signed distance, world mm) and `cells` (one voxel per\n"
                  "carvable cell on the lattice transform, value tau = 0.5 solid).\n\n") +
      kExitCodesHelp + "\noptions");
  main.add_options()("help,h", "show this help")
      ("output,o", po::value(&out), "output .vdb file")
      ("input", po::value(&in), "input model (.obj .stl .ply .off .3mf, or .vdb level set)");
  po::options_description all;
  all.add(main).add(modelOptions(f));
  auto vm = parseArgs(argc, argv, all);
  if (vm.count("help")) {
    std::cout << all << "\n";
    return kExitOk;
  }
  if (in.empty()) throw Error(ErrorCode::kBadOptions, "no input file given (see --help)");
  if (out.empty()) throw Error(ErrorCode::kBadOptions, "no output given: use -o OUT.vdb");
  checkModelFlags(f, vm);
  if (f.base_cut_auto)
    throw Error(ErrorCode::kBadOptions, "--base-cut auto needs a goal: use it with sfcarve carve");
  checkWritable(out, run);
  auto tc = setThreads(f.threads);
  setUpOutput(run, f.verbose);
  Stopwatch total;
  PrepareResult r = prepare(in, f.prepare, run);
  for (const auto& w : r.warnings) std::fprintf(stderr, "sfcarve: warning: %s\n", w.c_str());
  Structure s = Structure::uniform(r.lattice.grid, 0.5);
  openvdb::GridPtrVec grids;
  grids.push_back(inInputFrame(r.shell.interior, r.origin_mm));  // input frame (prepare.h)
  grids.push_back(makeCellsGrid(s, r.origin_mm));
  openvdb::MetaMap meta;
  addLatticeMetadata(meta, r.lattice.grid->geom, r.origin_mm);
  meta.insertMeta("shell_mm", openvdb::DoubleMetadata(f.prepare.shell.shell_mm));
  meta.insertMeta("voxel_mm", openvdb::DoubleMetadata(r.shell.voxel_mm));
  Stopwatch w;
  writeVdb(out, grids, meta, run);
  run.stageTime("write", w.seconds());
  const double frac = r.lattice.carvable_volume_mm3 / r.body.v;
  std::printf("input        %s\n", in.c_str());
  std::printf("voxel        %.4g mm\n", r.shell.voxel_mm);
  std::printf("cell         %.4g mm (alpha %.4g deg, delta %.4g mm)\n", r.cell_mm,
              r.lattice.grid->geom.alpha_deg, r.lattice.grid->geom.delta());
  std::printf("cells        %zu carvable of %zu tested\n", r.lattice.grid->size(), r.lattice.candidates);
  std::printf("body volume  %.6g mm^3\n", r.body.v);
  if (r.base_cut_applied)
    std::printf("base cut     %.4g mm at z %.4g mm: removed %.6g mm^3, cap %.6g mm^2 (%zu loops)\n",
                r.base_cut.depth_mm, toInputFrame(r.base_cut.plane_z, r.origin_mm.z()),
                r.base_cut.removed_volume_mm3,
                r.base_cut.cap_area_mm2, r.base_cut.cap_loops);
  std::printf("carvable     %.6g mm^3 (%.1f%% of the body)\n", r.lattice.carvable_volume_mm3, 100 * frac);
  std::printf("time         read %.3f s, shell %.3f s, lattice %.3f s, write %.3f s, total %.3f s\n",
              r.read_seconds, r.shell.seconds, r.lattice.seconds, w.seconds(), total.seconds());
  std::printf("wrote        %s\n", out.c_str());
  return kExitOk;
}

}  // namespace sfcarve::cli
