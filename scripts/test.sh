#!/usr/bin/env bash
# Installs what is missing, builds, runs the whole GoogleTest suite (Release), then the
# ASan+UBSan build of the suite. Exit code non-zero when any test fails.
set -euo pipefail
cd "$(dirname "$0")/.."
# The slicers the suite checks prints against (tests/prusa_slicer_test.cc; CuraEngine and
# Cura's printer definitions for tests/cura_slicer_test.cc) and Blender with OpenVDB's Python
# module (ctest Blender.inspect, tests/blender/); not in setup.sh, to keep the first build
# light. Same dpkg check as setup.sh: installed only when missing.
TEST_PKGS=(prusa-slicer cura-engine cura blender python3-openvdb)
bash scripts/install-missing.sh test "${TEST_PKGS[@]}"
# The benchmarks are not part of the test command (setup.sh builds them; docs/performance.md).
bash scripts/setup.sh build -DSFCARVE_BUILD_BENCH=OFF
# The bounded fuzz runs (FuzzReaders.*) run in the sanitizer build only, where a memory error
# is found and not only a crash.
(cd build && ctest --output-on-failure -j"$(nproc)" -E 'FuzzReaders\.')
# 500 mutated inputs per mesh format in the sanitized fuzz run (FuzzReaders.Bounded; 2,000 by
# default, about 150 s sanitized): the test command's time budget (about 25 minutes on 2 cores from
# a fresh clone; README, docs/build.md).
bash scripts/setup.sh build-asan -DCMAKE_BUILD_TYPE=Sanitize -DSFCARVE_SANITIZE=ON -DSFCARVE_BUILD_BENCH=OFF \
  -DSFCARVE_FUZZ_ITERATIONS=500
# Of the full-size sample carves (Samples/CarveSample.*) only the tower runs sanitized (31 s
# there, and it covers the same code paths); spheres and ellipsoid (44 s and 40 s sanitized)
# run in the Release suite above only, to keep the whole command within its budget (25 minutes
# on 2 cores; docs/build.md).
# The slicer tests (PrusaSlicer.*: a tower carve and two PrusaSlicer runs; Cura.*: two tower
# carves sliced by CuraEngine) run in the Release suite only; the G-code reader they use is
# covered sanitized by gcode_test. Blender.inspect
# (Blender headless on a coarse carve) runs in the Release suite only.
# The full-size spin/yo-yo sample carves (Samples/CarveSpinSample.*, about 20 s each in Release),
# the float samples (FloatSamples.*: two carves, 18 s in Release; the float goal runs sanitized
# in float_test and hydrostatics_test)
# and the base-cut search on the scan sample (BaseCutSearch.AutoCut*: about 15 full carves) run in the
# Release suite only; the spin goal and the base cut are covered sanitized by spin_test,
# objectives_test, base_cut_test and CarveCli.UnspinnableModelExitsThreeAndWritesBest.
# The four brute-force integral checks of the print model (PrintModel.*BruteForce*: 160^3
# samples each, 30-70 s sanitized) run in the Release suite only; they check arithmetic against
# arithmetic, and print_model.cc runs sanitized in the other PrintModel.* and PrintCarve.* tests.
# Of the repair stage's tests (CGAL, compiled at -O1 with the sanitizers, runs 10-20x slower
# there) the level-set rebuild measured against the exact union
# (Repair.SelfIntersectingShellComesFromTheLevelSetWithinHalfAVoxel: 184 s sanitized, 9 s in
# Release), the seven dirty models through the CLI (DirtyModels.CarveTo*: 77 s) and the
# one-surface check of the base-cut search (BaseCutSearch.SolidScan*: 30 s) run in the Release
# suite only; every step of the repair, the level set and decimation included
# (Repair.SameResultAtOneAndTwoThreads), runs sanitized in the other Repair.* tests.
# CarveCli.NoSolverLogLines* (20 s sanitized: a whole CLI carve, to check that glog stays
# silent) runs in the Release suite only; the carve it runs is covered sanitized by the tower's.
# Every other test, including the carve pipeline tests on smaller models, the reliability
# tests and the bounded fuzz runs (FuzzReaders.*), runs sanitized.
# LSan: tests/lsan.supp lists the two third-party leaks (assimp's 3MF error path, OpenVDB's
# readTopology on a corrupt .vdb).
# allocator_may_return_null=1: a corrupt file's absurd size (e.g. OpenVDB's blosc header) makes
# `new` throw std::bad_alloc as in the Release build, instead of ASan aborting the process.
(cd build-asan && ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 \
   LSAN_OPTIONS=suppressions="$PWD/../tests/lsan.supp":print_suppressions=0 UBSAN_OPTIONS=print_stacktrace=1 \
   ctest --output-on-failure -j"$(nproc)" \
     -E 'CarveSample.*(spheres|ellipsoid)|CarveSpinSample|FloatSamples\.|BaseCutSearch\.(AutoCut|SolidScan)|PrintModel\..*BruteForce|PrusaSlicer\.|Cura\.|Blender\.|Repair\.SelfIntersectingShell|DirtyModels\.CarveTo|CarveCli\.NoSolverLogLines')
