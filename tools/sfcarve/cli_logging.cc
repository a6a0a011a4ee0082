#include "cli_logging.h"

#include <glog/logging.h>

namespace sfcarve::cli {

void quietThirdPartyLogging() { FLAGS_minloglevel = google::GLOG_FATAL; }

void verboseThirdPartyLogging() {
  FLAGS_logtostderr = true;  // never log files
  FLAGS_minloglevel = google::GLOG_INFO;
  if (!google::IsGoogleLoggingInitialized()) google::InitGoogleLogging("sfcarve");
}

}  // namespace sfcarve::cli
