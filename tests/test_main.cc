// The main() of every test executable: GoogleTest's, with glog as quiet as the CLI keeps it
// (tools/sfcarve/cli_logging.h): Ceres logs through glog, and its lines are not for the test
// output. Set here, by the program, not by the library.
#include <glog/logging.h>
#include <gtest/gtest.h>

int main(int argc, char** argv) {
  FLAGS_minloglevel = google::GLOG_FATAL;
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
