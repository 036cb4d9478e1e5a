#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: installs what is missing, builds, then opens the
# editor where there is a display, or deforms and renders the built-in tube headless.
# Extra arguments go to `arap edit` (a mesh or a scenario to open).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j"$(nproc)" --target arap
arap=build/engine/apps/arap

if [ -n "${DISPLAY:-}" ] && "$arap" edit --help > /dev/null 2>&1; then
  exec "$arap" edit "${@:-assets/tube_bend.json}"
fi

mkdir -p out
"$arap" deform assets/tube_bend.json -o out/tube_bend.obj --report out/tube_bend_report.json
echo "wrote out/tube_bend.obj and out/tube_bend_report.json"
if "$arap" render --help > /dev/null 2>&1; then
  "$arap" render assets/tube_bend.json -o out/tube_bend.png --show-rest
  echo "wrote out/tube_bend.png"
fi
