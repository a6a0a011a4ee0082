#!/usr/bin/env bash
# Installs what is missing, builds, runs the whole GoogleTest suite (Release), then the
# ASan+UBSan build of the suite. Exit code non-zero when any test fails.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh build
(cd build && ctest --output-on-failure -j"$(nproc)")
bash scripts/setup.sh build-asan -DCMAKE_BUILD_TYPE=Sanitize -DSFCARVE_SANITIZE=ON -DSFCARVE_BUILD_BENCH=OFF
(cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
   ctest --output-on-failure -j"$(nproc)" -LE no_asan)
