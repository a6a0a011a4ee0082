// Running the built sfcarve CLI from a test: exit code, stdout and stderr.
#pragma once
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace sfcarve {
namespace testing {

// The whole content of a file ("" when it cannot be read).
inline std::string slurpFile(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct CliRun {
  int code = -1;  // exit code; -1 when the process did not exit normally
  std::string out, err;
};

// Runs `SFCARVE_BINARY_DIR/bin/sfcarve ARGS` through the shell, stdout and stderr captured in
// files `stdout` and `stderr` of `dir`.
inline CliRun runSfcarve(const std::string& args, const std::filesystem::path& dir) {
  const std::string o = (dir / "stdout").string(), e = (dir / "stderr").string();
  const std::string cmd =
      std::string(SFCARVE_BINARY_DIR) + "/bin/sfcarve " + args + " >" + o + " 2>" + e;
  const int st = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = slurpFile(o);
  r.err = slurpFile(e);
  return r;
}

}  // namespace testing
}  // namespace sfcarve
