#include "cli_run.h"

#include <csignal>
#include <cstdio>
#include <exception>
#include <new>


namespace sfcarve::cli {

const char kExitCodesHelp[] =
    "exit codes: 0 ok, 1 a check failed (verify), 2 bad input, options or output path,\n"
    "            3 goal not reachable by carving alone (carve; the best result is still\n"
    "            written), 4 internal error, 130 / 143 interrupted by SIGINT / SIGTERM (no\n"
    "            partial output is kept)\n";

void printError(const std::string& message) {
  std::string one = message;
  for (auto& ch : one)
    if (ch == '\n') ch = ' ';
  std::fprintf(stderr, "sfcarve: error: %s\n", one.c_str());
}

namespace {

struct OptionFlag {
  const char* option;
  const char* flag;
};

// Library option fields that have a flag (model_options.h, goal_options.h, cmd_carve.cc,
// cmd_verify.cc).
constexpr OptionFlag kOptionFlags[] = {
    {"CarveOptions::t_min_mm", "--tmin"},
    {"CarveOptions::contact_eps_mm", "--contact-eps"},
    {"CarveOptions::max_iterations", "--max-iter"},
    {"CarveOptions::goal", "--goal"},
    {"StandGoal::target", "--target"},
    {"StandGoal::min_margin_mm", "--min-margin"},
    {"YoyoGoal::axis", "--axis"},
    {"SpinningGoal::spin_point", "--spin-point"},
    {"FloatGoal::tol_mm", "--float-tol-mm"},
    {"FloatGoal::min_gm_mm", "--min-gm"},
    {"FloatGoal::reserve", "--reserve"},
    {"FloatOptions::density_g_cm3", "--density"},
    {"FloatOptions::fluid_density_g_cm3", "--fluid-density"},
    {"SpinWeights::w_spin", "--w-spin"},
    {"SpinWeights::w_com", "--w-com"},
    {"SpinWeights::w_axis", "--w-axis"},
    {"SpinTolerance::axis_deg", "--spin-tol-deg"},
    {"SpinTolerance::com_mm", "--spin-tol-mm"},
    {"VoidMeshOptions::samples_per_cell", "--samples-per-cell"},
    {"VoidMeshOptions::adaptivity", "--adaptivity"},
    {"BaseCutOptions::depth_mm", "--base-cut"},
    {"BaseCutSearchOptions::max_cut_mm", "--max-base-cut"},
    {"OrientSearchOptions::max_tilt_deg", "--max-tilt"},
    {"VerifyOptions::min_margin_mm", "--min-margin"},
    {"GcodeOptions::filament_diameter_mm", "--filament-diameter"},
    {"GcodeOptions::default_width_mm", "--line-width"},
    {"LatticeOptions::cell_mm", "--cell"},
    {"LatticeOptions::alpha_deg", "--alpha"},
    {"ShellOptions::voxel_mm", "--voxel"},
    {"ShellOptions::shell_mm", "--shell"},
    {"PrepareOptions::grid_name", "--grid"},
    {"WorkLimits::max_cells", "--max-cells"},
    {"WorkLimits::max_voxels", "--max-voxels"},
};

}  // namespace

std::string flagForOption(const std::string& option) {
  for (const auto& of : kOptionFlags)
    if (option == of.option) return of.flag;
  return "";
}

std::vector<std::pair<std::string, std::string>> optionFlags() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& of : kOptionFlags) out.emplace_back(of.option, of.flag);
  return out;
}

std::string cliMessage(const Error& e) {
  std::string m = e.what();
  for (const auto& of : kOptionFlags) {
    const std::string name = of.option, flag = of.flag;
    for (size_t at = m.find(name); at != std::string::npos; at = m.find(name, at + flag.size()))
      m.replace(at, name.size(), flag);
  }
  const std::string flag = flagForOption(e.option());
  if (!flag.empty() && m.find(flag) == std::string::npos) m = flag + ": " + m;
  return m;
}

int runGuarded(const std::function<int()>& body, const ErrorSink& sink, const RunContext* run) {
  const ErrorSink report = sink ? sink : ErrorSink(printError);
  // Once the run is cancelled, whatever ended the body (e.g. a reader's child process ended by
  // the terminal's SIGINT) is reported as the interruption.
  const auto cancelled = [&] { return run && run->cancelRequested(); };
  const auto interrupted = [&] {
    try {
      run->throwIfCancelled();
    } catch (const Error& c) {
      report(c.what());
    }
    return 128 + (run->cancelSignal() > 0 ? run->cancelSignal() : SIGINT);
  };
  try {
    const int rc = body();
    // A signal that came after the last poll: the outputs are complete, the exit code says so.
    if (cancelled()) return 128 + (run->cancelSignal() > 0 ? run->cancelSignal() : SIGINT);
    return rc;
  } catch (const Error& e) {
    if (cancelled()) return interrupted();
    report(cliMessage(e));
    return exitCode(e);
  } catch (const std::bad_alloc&) {
    if (cancelled()) return interrupted();
    report("out of memory");
    return kExitInternal;
  } catch (const std::exception& e) {
    if (cancelled()) return interrupted();
    report(std::string("internal error: ") + e.what());
    return kExitInternal;
  } catch (...) {
    if (cancelled()) return interrupted();
    report("internal error: unknown exception");
    return kExitInternal;
  }
}

}  // namespace sfcarve::cli
