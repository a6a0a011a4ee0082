// sfcarve: support-free interior carving. Dispatches to one subcommand per file; errors are
// mapped to exit codes in one place (cli_run.h).
#include <cstdio>
#include <string>

#include "cli_logging.h"
#include "cli_run.h"
#include "cli_signals.h"
#include "sfcarve/core/error.h"
#include "sfcarve/core/huge_pages.h"
#include "sfcarve/core/run_context.h"
#include "sfcarve/core/version.h"

namespace sfcarve::cli {
// Each subcommand runs its stages with `run`, the CLI's one run context (progress sink set by
// the subcommand, cancelled by the signal handlers).
int runVoxelize(int argc, char** argv, RunContext& run);
int runCarve(int argc, char** argv, RunContext& run);
int runVerify(int argc, char** argv, RunContext& run);
int runSection(int argc, char** argv, RunContext& run);
}  // namespace sfcarve::cli

static void usage(std::FILE* f) {
  std::fprintf(f,
               "sfcarve - carve support-free interior voids so a 3D print stands or spins\n"
               "\n"
               "usage: sfcarve COMMAND [options]   (sfcarve COMMAND --help for its options)\n"
               "       sfcarve --version\n"
               "\n"
               "commands:\n"
               "  voxelize IN -o OUT.vdb        shell level set + carvable lattice cells\n"
               "  carve IN --goal stand -o DIR  optimise voids; writes DIR/NAME.{stl,vdb,json}\n"
               "  verify MESH [--stand|--spin]  independent printability and mass check\n"
               "  section REPORT.json -o F.png  cross-section picture of a carve (voids, shell)\n"
               "\n"
               "%s",
               sfcarve::cli::kExitCodesHelp);
}

// Runs subcommand `cmd` (argv[0] is the command name); throws Error(kBadOptions) for an
// unknown command.
static int dispatch(const std::string& cmd, int argc, char** argv, sfcarve::RunContext& run) {
  if (cmd == "voxelize") return sfcarve::cli::runVoxelize(argc, argv, run);
  if (cmd == "carve") return sfcarve::cli::runCarve(argc, argv, run);
  if (cmd == "verify") return sfcarve::cli::runVerify(argc, argv, run);
  if (cmd == "section") return sfcarve::cli::runSection(argc, argv, run);
  throw sfcarve::Error(sfcarve::ErrorCode::kBadOptions,
                       "unknown command '" + cmd + "' (try sfcarve --help)");
}

int main(int argc, char** argv) {
  sfcarve::reexecWithHugePages(argv);  // first: glibc reads its tunables at start (huge_pages.h)
  if (argc < 2) {
    usage(stderr);
    return sfcarve::kExitBadInput;
  }
  const std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    usage(stdout);
    return sfcarve::kExitOk;
  }
  if (cmd == "--version") {
    std::printf("sfcarve %s\n", sfcarve::kVersion);
    return sfcarve::kExitOk;
  }
  sfcarve::cli::quietThirdPartyLogging();  // Ceres' glog lines only with --verbose
  // The one run context: never destroyed, so the signal watchdog can use it until _exit.
  sfcarve::RunContext* run = new sfcarve::RunContext();
  sfcarve::cli::installSignalHandlers(run);
  return sfcarve::cli::runGuarded([&] { return dispatch(cmd, argc - 1, argv + 1, *run); },
                                  nullptr, run);
}
