// Transparent huge pages for glibc's malloc (Linux, glibc >= 2.35).
//
// A carve allocates and frees arrays of tens to hundreds of MB per stage. With 4 KiB pages each
// one is faulted in page by page: at 232k cells about 10 % of the CPU samples were the kernel's
// page-fault path, and two threads faulting at once wait on each other in the kernel, so the
// parallel stages gained less from the second core. glibc's tunable glibc.malloc.hugetlb=1
// makes malloc ask for transparent huge pages (madvise) for its heap and its large blocks, but
// glibc reads tunables only at process start: a front end calls reexecWithHugePages() first
// thing in main(), which runs the same program again with the tunable set (docs/performance.md).
#pragma once
#include <string>

namespace sfcarve {

// The decision of reexecWithHugePages(), a pure function of its inputs (for tests).
// `tunables`: the current GLIBC_TUNABLES (nullptr when unset); `thp_enabled`: the contents of
// /sys/kernel/mm/transparent_hugepage/enabled ("" when unreadable); `opt_out`: the value of
// SFCARVE_HUGE_PAGES (nullptr when unset; "0" turns this off); `glibc_version` such as "2.36";
// `ld_preload`: LD_PRELOAD (nullptr when unset).
// Returns the GLIBC_TUNABLES value to run with, or "" when the program should run as it is
// (already set, turned off, huge pages "[never]" or unknown, glibc too old, or a non-empty
// LD_PRELOAD: another allocator or a tool such as valgrind or heaptrack, left alone).
std::string hugePagesTunables(const char* tunables, const std::string& thp_enabled,
                              const char* opt_out, const std::string& glibc_version,
                              const char* ld_preload = nullptr);

// When hugePagesTunables() of this process asks for it, sets GLIBC_TUNABLES and the marker
// SFCARVE_HUGE_PAGES_EXEC=1 and replaces the process by /proc/self/exe with the same argv (the
// same pid, so signals and exit codes are unchanged). Returns when nothing was to be done, when
// the marker is set already (no loop if the tunable were dropped) or when the exec failed (the
// environment is then restored). A no-op under AddressSanitizer (its own allocator) and off
// Linux/glibc. Call before any thread is started.
void reexecWithHugePages(char** argv);

// True when this process runs with glibc.malloc.hugetlb set (for the report's timings).
bool mallocHugePages();

}  // namespace sfcarve
