// What third-party libraries print. Ceres logs through glog, which by default writes its
// warnings and errors to stderr (and "Logging before InitGoogleLogging() is written to STDERR"
// first); those lines are not for users. The library keeps Ceres itself silent
// (Solver::Options::logging_type); glog's own flags are the front end's to set.
#pragma once

namespace sfcarve::cli {

// glog prints nothing below FATAL (no INFO, WARNING or ERROR line, so no "Logging before
// InitGoogleLogging()" line either). Call once at the start of main(), before any work.
void quietThirdPartyLogging();

// --verbose: glog prints every message to stderr (initialised without log files).
void verboseThirdPartyLogging();

}  // namespace sfcarve::cli
