#!/usr/bin/env bash
# Installs the Debian packages sfcarve needs (only the missing ones) and builds build/bin/sfcarve.
# Usage: scripts/setup.sh [build-dir] [extra cmake args...]   (configure log: BUILD/cmake-configure.log)
set -euo pipefail
cd "$(dirname "$0")/.."
PKGS=(cmake g++ make pkg-config
      libopenvdb-dev libopenvdb-tools libboost-iostreams-dev libtbb-dev libceres-dev libeigen3-dev
      libboost-program-options-dev libgtest-dev libassimp-dev libbenchmark-dev nlohmann-json3-dev
      libgoogle-glog-dev libpng-dev libcgal-dev libgmp-dev libmpfr-dev)
bash scripts/install-missing.sh setup "${PKGS[@]}"
BUILD=${1:-build}
shift || true
# Warnings are errors in these scripts (CMakeLists.txt: off for a build by hand). The configure
# log goes inside the build directory, so the checkout stays clean (git status).
mkdir -p "$BUILD"
LOG="$BUILD/cmake-configure.log"
# ccache, when installed, makes rebuilds in a second build dir or clone cheap (not required).
LAUNCHER=()
if command -v ccache > /dev/null; then LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
# The benchmarks are on unless the caller says otherwise (scripts/test.sh turns them off): set
# here, not left to the cache, so a build dir the test command configured builds them again.
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DCMAKE_COMPILE_WARNING_AS_ERROR=ON \
  -DSFCARVE_BUILD_BENCH=ON "${LAUNCHER[@]}" "$@" > "$LOG" 2>&1 ||
  { cat "$LOG"; exit 1; }
cmake --build "$BUILD" -j"$(nproc)"
