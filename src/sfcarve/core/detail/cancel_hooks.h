// Adapters that let OpenVDB and Ceres poll the cancel flag (cancel.h). Header-only; include
// only where OpenVDB / Ceres are used anyway.
#pragma once
#include "sfcarve/core/cancel.h"

#ifdef SFCARVE_CANCEL_OPENVDB
#include <openvdb/util/NullInterrupter.h>
namespace sfcarve {
// Pass to openvdb::tools::meshToVolume / LevelSetFilter ...; the caller must
// throwIfCancelled() after the call (an interrupted OpenVDB call returns a partial grid).
struct CancelInterrupter final : openvdb::util::NullInterrupter {
  bool wasInterrupted(int /*percent*/ = -1) override { return cancelRequested(); }
};
}  // namespace sfcarve
#endif

#ifdef SFCARVE_CANCEL_CERES
#include <ceres/iteration_callback.h>
namespace sfcarve {
// Add to Solver::Options::callbacks; the caller must throwIfCancelled() after Solve().
class CancelIterationCallback final : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return cancelRequested() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
};
}  // namespace sfcarve
#endif
