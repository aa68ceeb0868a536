#!/usr/bin/env bash
# Sets up what is missing (scripts/setup.sh), then configures and builds with a preset.
# Usage: scripts/build.sh [preset]   (openmp by default; see CMakePresets.json)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
preset=${1:-openmp}
bash "$here/scripts/setup.sh"
extra=()
if [ -z "${Kokkos_ROOT:-}" ] && [ -z "${CMAKE_PREFIX_PATH:-}" ]; then
  extra+=("-DCMAKE_PREFIX_PATH=${SPLATSIM_DEPS:-$HOME/.cache/splatsim}/kokkos-3.4.1-openmp")
fi
cd "$here"
cmake --preset "$preset" "${extra[@]}" >/dev/null
cmake --build --preset "$preset" -j"$(nproc)"
