#!/usr/bin/env bash
# ctest Blender.inspect: carves the tower coarsely, then runs Blender headless on it
# (tests/blender/check_inspect.py asserts from inside Blender).
# Usage: blender_test.sh SFCARVE GRID_FACTS SOURCE_DIR WORK_DIR
set -euo pipefail
SFCARVE=$1 FACTS=$2 SRC=$3 WORK=$4
if ! command -v blender > /dev/null; then
  echo "FAIL: blender is not installed (scripts/test.sh installs it: apt-get install blender python3-openvdb)"
  exit 1
fi
rm -rf "$WORK"
mkdir -p "$WORK"
"$SFCARVE" carve "$SRC/vdb_samples/tower.obj" --goal stand --cell 2.5 --min-margin 0 --threads 2 -o "$WORK/tower" > "$WORK/carve.log"
"$FACTS" "$WORK/tower/tower.json" > "$WORK/facts.json"
cat "$WORK/facts.json"
blender -b --factory-startup --python-exit-code 1 --python "$SRC/tests/blender/check_inspect.py" -- \
  "$WORK/tower/tower.json" "$WORK/facts.json" "$SRC/vdb_samples/tower.obj" "$WORK" 2>&1 \
  | grep -v '^Fra:' | tee "$WORK/blender.log"
rc=${PIPESTATUS[0]}
grep -q "check_inspect: all checks passed" "$WORK/blender.log" || { echo "FAIL: see above"; exit 1; }
exit "$rc"
