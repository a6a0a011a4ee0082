// What the slicer tests (prusa_slicer_test.cc, cura_slicer_test.cc) share: a work directory per
// test and process, its removal, and a shell command run with its output into a log.
#pragma once
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace sfcarve::testing {

// TMP/<prefix><pid>/<test name>, created.
inline std::filesystem::path slicerWorkDir(const std::string& prefix) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / (prefix + std::to_string(::getpid())) /
      ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::create_directories(d);
  return d;
}

// Removes a passed test's directory, and the per-process one above it once empty.
inline void cleanSlicerWorkDir(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  std::filesystem::remove(dir.parent_path(), ec);  // fails (harmlessly) while another test's dir exists
}

// Runs a shell command with stdout and stderr into `log`; returns the exit code.
inline int shellToLog(const std::string& cmd, const std::filesystem::path& log) {
  const int st = std::system((cmd + " >" + log.string() + " 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

}  // namespace sfcarve::testing
