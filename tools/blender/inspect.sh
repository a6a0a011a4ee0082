#!/usr/bin/env bash
# Renders / saves a carve in Blender: tools/blender/inspect.sh OUTDIR/NAME.json [--png FILE]
#   [--blend FILE] [--cut x|y|z|none] [--at MM] [--size WxH] [--samples N] [--volume]
#   [--beside INPUT_MESH]
# Runs `blender -b --python tools/blender/sfcarve_inspect.py -- ARGS` (see docs/inspect.md).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
if ! command -v blender > /dev/null; then
  echo "inspect.sh: blender is not installed. On Debian/Ubuntu: sudo apt-get install blender" >&2
  echo "  (Blender 3.4 or later; the tests also need python3-openvdb)" >&2
  exit 2
fi
if [ $# -lt 1 ]; then
  sed -n 2,4p "$0" >&2
  exit 2
fi
exec blender -b --factory-startup --python-exit-code 1 --python "$here/sfcarve_inspect.py" -- "$@"
