// sfcarve: support-free interior carving. Dispatches to one subcommand per file.
#include <cstdio>
#include <cstring>
#include <string>

#include "cli_common.h"
#include "sfcarve/error.h"

namespace sfcarve::cli {
#ifdef SFCARVE_HAVE_voxelize
int runVoxelize(int argc, char** argv);
#endif
#ifdef SFCARVE_HAVE_carve
int runCarve(int argc, char** argv);
#endif
#ifdef SFCARVE_HAVE_verify
int runVerify(int argc, char** argv);
#endif
}  // namespace sfcarve::cli

static void usage(std::FILE* f) {
  std::fprintf(f,
               "sfcarve - carve support-free interior voids so a 3D print stands or spins\n"
               "\n"
               "usage: sfcarve COMMAND [options]   (sfcarve COMMAND --help for its options)\n"
               "\n"
               "commands:\n"
               "  voxelize IN -o OUT.vdb        shell level set + carvable lattice cells\n"
               "  carve IN --goal stand -o DIR  optimise voids; writes DIR/NAME.{stl,vdb,json}\n"
               "  verify MESH [--stand|--spin]  independent printability and mass check\n"
               "\n"
               "exit codes: 0 ok, 1 a check failed, 2 bad input or usage, 3 goal not reachable\n");
}

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  const std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    usage(stdout);
    return 0;
  }
  if (cmd == "--version") {
    std::printf("sfcarve 0.1.0\n");
    return 0;
  }
  try {
#ifdef SFCARVE_HAVE_voxelize
    if (cmd == "voxelize") return sfcarve::cli::runVoxelize(argc - 1, argv + 1);
#endif
#ifdef SFCARVE_HAVE_carve
    if (cmd == "carve") return sfcarve::cli::runCarve(argc - 1, argv + 1);
#endif
#ifdef SFCARVE_HAVE_verify
    if (cmd == "verify") return sfcarve::cli::runVerify(argc - 1, argv + 1);
#endif
  } catch (const sfcarve::Error& e) {
    sfcarve::cli::printError(e.what());
    return e.exitCode();
  } catch (const std::bad_alloc&) {
    sfcarve::cli::printError("out of memory");
    return 4;
  } catch (const std::exception& e) {
    sfcarve::cli::printError(e.what());
    return 2;
  }
  sfcarve::cli::printError("unknown command '" + cmd + "' (try sfcarve --help)");
  return 2;
}
