// Adapters that let OpenVDB and Ceres poll a run's cancel state (run_context.h). Header-only;
// include only where OpenVDB / Ceres are used anyway.
#pragma once
#include "sfcarve/core/run_context.h"

#ifdef SFCARVE_CANCEL_OPENVDB
#include <openvdb/util/NullInterrupter.h>
namespace sfcarve {
// Pass to openvdb::tools::meshToVolume / LevelSetFilter ...; the caller must
// run.throwIfCancelled() after the call (an interrupted OpenVDB call returns a partial grid).
struct CancelInterrupter : openvdb::util::NullInterrupter {
  explicit CancelInterrupter(const RunContext& r) : run(r) {}
  bool wasInterrupted(int /*percent*/ = -1) override { return run.cancelRequested(); }
  const RunContext& run;
};
}  // namespace sfcarve
#endif

#ifdef SFCARVE_CANCEL_CERES
#include <ceres/iteration_callback.h>
namespace sfcarve {
// Add to Solver::Options::callbacks; the caller must run.throwIfCancelled() after Solve().
class CancelIterationCallback final : public ceres::IterationCallback {
 public:
  explicit CancelIterationCallback(const RunContext& run) : run_(run) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return run_.cancelRequested() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  const RunContext& run_;
};
}  // namespace sfcarve
#endif
