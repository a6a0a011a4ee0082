#include "sfcarve/core/huge_pages.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>

#if defined(__linux__) && defined(__GLIBC__)
#include <gnu/libc-version.h>
#include <unistd.h>
#define SFCARVE_HUGE_PAGES_REEXEC 1
#endif
#if defined(__SANITIZE_ADDRESS__)
#undef SFCARVE_HUGE_PAGES_REEXEC
#endif

namespace sfcarve {

namespace {

constexpr const char* kTunable = "glibc.malloc.hugetlb";
constexpr const char* kMarker = "SFCARVE_HUGE_PAGES_EXEC";

}  // namespace

std::string hugePagesTunables(const char* tunables, const std::string& thp_enabled,
                              const char* opt_out, const std::string& glibc_version,
                              const char* ld_preload) {
  if (opt_out && std::strcmp(opt_out, "0") == 0) return "";
  if (ld_preload && *ld_preload) return "";
  if (tunables && std::strstr(tunables, kTunable)) return "";  // the user's setting wins
  // "always [madvise] never": the bracketed word is the mode; madvise or always will do.
  if (thp_enabled.find("[always]") == std::string::npos &&
      thp_enabled.find("[madvise]") == std::string::npos)
    return "";
  int major = 0, minor = 0;
  if (std::sscanf(glibc_version.c_str(), "%d.%d", &major, &minor) != 2) return "";
  if (major < 2 || (major == 2 && minor < 35)) return "";  // the tunable came with 2.35
  const std::string mine = std::string(kTunable) + "=1";
  return tunables && *tunables ? std::string(tunables) + ":" + mine : mine;
}

void reexecWithHugePages(char** argv) {
#ifdef SFCARVE_HUGE_PAGES_REEXEC
  if (!argv || !argv[0] || std::getenv(kMarker)) return;
  std::string thp;
  std::ifstream f("/sys/kernel/mm/transparent_hugepage/enabled");
  std::getline(f, thp);
  const char* old = std::getenv("GLIBC_TUNABLES");
  const bool had = old != nullptr;
  const std::string before = had ? old : "";
  const std::string want = hugePagesTunables(old, thp, std::getenv("SFCARVE_HUGE_PAGES"),
                                             gnu_get_libc_version(), std::getenv("LD_PRELOAD"));
  if (want.empty()) return;
  if (setenv("GLIBC_TUNABLES", want.c_str(), 1) == 0 && setenv(kMarker, "1", 1) == 0)
    execv("/proc/self/exe", argv);
  // Not replaced (no /proc, say, or no memory for the environment): go on as before.
  if (had) setenv("GLIBC_TUNABLES", before.c_str(), 1);
  else unsetenv("GLIBC_TUNABLES");
  unsetenv(kMarker);
#else
  (void)argv;
#endif
}

bool mallocHugePages() {
  const char* t = std::getenv("GLIBC_TUNABLES");
  return t && std::strstr(t, (std::string(kTunable) + "=1").c_str()) != nullptr;
}

}  // namespace sfcarve
