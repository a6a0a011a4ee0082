// sfcarve section OUTDIR/NAME.json --axis x|y|z --at MM -o FILE.png : a cross-section picture
// of a carve's outputs (material, shell, voids, support polygon, centres of mass, scale bar).
#include <cstdio>
#include <iostream>

#include "cli_common.h"
#include "cli_run.h"
#include "model_options.h"
#include "sfcarve/core/atomic_file.h"
#include "sfcarve/core/error.h"
#include "sfcarve/check/section.h"

namespace sfcarve::cli {

int runSection(int argc, char** argv, RunContext& run) {
  SectionOptions so;
  std::string in, out, axis = "z";
  po::options_description main(
      std::string("usage: sfcarve section OUTDIR/NAME.json --axis x|y|z --at MM -o FILE.png\n\n"
                  "Cuts the carve's mesh (NAME.stl beside the report) by the plane AXIS = MM\n"
                  "and draws it (docs/inspect.md): white outside, dark grey the uncarved outer\n"
                  "shell (from NAME.vdb's `shell` grid), tan carvable material, red voids; green\n"
                  "the support polygon, a blue cross the predicted and a magenta ring the\n"
                  "measured centre of mass (projected onto the plane), a black scale bar.\n\n") +
      kExitCodesHelp + "\noptions");
  main.add_options()("help,h", "show this help")
      ("input", po::value(&in), "carve report OUTDIR/NAME.json")
      ("output,o", po::value(&out), "output .png file")
      ("axis", po::value(&axis)->default_value("z"), "plane normal: x | y | z")
      ("at", po::value(&so.at_mm), "plane position along the axis, mm (default: the measured "
                                   "centre of mass)")
      ("pixel", po::value(&so.pixel_mm)->default_value(0.0, "auto"), "pixel size, mm")
      ("max-pixels", po::value(&so.max_pixels)->default_value(480),
       "longest image side with --pixel auto");
  auto vm = parseArgs(argc, argv, main);
  if (vm.count("help")) {
    std::cout << main << "\n";
    return kExitOk;
  }
  if (in.empty()) throw Error(ErrorCode::kBadOptions, "no report given (see --help)");
  if (out.empty()) throw Error(ErrorCode::kBadOptions, "no output given: use -o FILE.png");
  if (axis == "x") so.axis = 0;
  else if (axis == "y") so.axis = 1;
  else if (axis == "z") so.axis = 2;
  else throw Error(ErrorCode::kBadOptions, "--axis must be x, y or z (got '" + axis + "')");
  const bool at_given = vm.count("at") > 0;
  if (!at_given) so.at_mm = sectionDefaultPosition(in, so.axis);
  std::string err;
  if (!so.IsValid(&err)) throw Error(ErrorCode::kBadOptions, err);
  checkWritable(out, run);
  const SectionResult r = sectionCarve(in, so, run);
  writeSectionPng(out, r, run);
  std::printf("section      %c = %.3f mm, %d x %d pixels of %.4f mm, scale bar %g mm\n",
              "xyz"[r.axis], r.at_mm, r.width, r.height, r.pixel_mm, r.scale_bar_mm);
  std::printf("pixels       outside %lld  shell %lld  interior %lld  void %lld%s\n",
              static_cast<long long>(r.counts[0]), static_cast<long long>(r.counts[1]),
              static_cast<long long>(r.counts[2]), static_cast<long long>(r.counts[3]),
              r.has_shell_grid ? "" : "  (no shell grid: material shown as interior)");
  std::printf("wrote        %s\n", out.c_str());
  return kExitOk;
}

}  // namespace sfcarve::cli
