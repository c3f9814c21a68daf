#!/usr/bin/env bash
# Installs dependencies, builds, and runs the main job on the built-in default:
# the virtual studio (a performer driven by a CMU clip, four virtual webcams)
# through segmentation, carving, visibility and tracking; poses land in out/.
# Extra arguments go to `hullcap run` (e.g. --live, --grid 64, --take DIR).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/tools/setup.sh" --build-dir "$here/build"
exec "$here/build/hullcap" run --out "$here/out" "$@"
