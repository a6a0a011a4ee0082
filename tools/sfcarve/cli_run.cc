#include "cli_run.h"

#include <cstdio>
#include <exception>
#include <new>

#include "sfcarve/core/cancel.h"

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

// Library option fields that have a flag (model_options.h, goal_options.h, cmd_carve.cc).
constexpr OptionFlag kOptionFlags[] = {
    {"CarveOptions::t_min_mm", "--tmin"},
    {"CarveOptions::contact_eps_mm", "--contact-eps"},
    {"CarveOptions::first_layer_height_mm", "--first-layer-height"},
    {"CarveOptions::max_iterations", "--max-iter"},
    {"StandGoal::target", "--target"},
    {"StandGoal::min_margin_mm", "--min-margin"},
    {"YoyoGoal::axis", "--axis"},
    {"SpinningGoal::spin_point", "--spin-point"},
    {"SpinWeights::w_spin", "--w-spin"},
    {"SpinWeights::w_com", "--w-com"},
    {"SpinWeights::w_axis", "--w-axis"},
    {"SpinTolerance::axis_deg", "--spin-tol-deg"},
    {"SpinTolerance::com_mm", "--spin-tol-mm"},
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

int runGuarded(const std::function<int()>& body, const ErrorSink& sink) {
  const ErrorSink report = sink ? sink : ErrorSink(printError);
  try {
    const int rc = body();
    // A signal that came after the last poll: the outputs are complete, the exit code says so.
    if (cancelRequested()) return exitCode(ErrorCode::kCancelled);
    return rc;
  } catch (const Error& e) {
    report(cliMessage(e));
    return exitCode(e.code());
  } catch (const std::bad_alloc&) {
    report("out of memory");
    return kExitInternal;
  } catch (const std::exception& e) {
    report(std::string("internal error: ") + e.what());
    return kExitInternal;
  } catch (...) {
    report("internal error: unknown exception");
    return kExitInternal;
  }
}

}  // namespace sfcarve::cli
