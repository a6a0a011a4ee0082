#!/usr/bin/env bash
# Cell counts and stage times of `sfcarve voxelize` for every shipped sample at 1 and 2 threads.
# Usage: scripts/measure-voxelize.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
B=${1:-build}
out=$(mktemp -d)
for f in vdb_samples/*.obj vdb_samples/*.vdb; do
  for t in 1 2; do
    line=$("$B/bin/sfcarve" voxelize "$f" --threads "$t" -o "$out/x.vdb" | grep -E '^(cells|time)' | tr -s ' ' | paste -sd' ')
    echo "$(basename "$f") threads=$t $line"
  done
done
rm -rf "$out"
