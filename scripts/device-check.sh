#!/usr/bin/env bash
# The GPU path on whatever Vulkan device this machine has, in one run: a Release build, the GPU
# tests (they turn validation on and fail on any message), gpu_bench on indorelax (12k), igea
# (134k) and a generated tube of about 1M vertices, a headless render of igea with its pass
# times, and (not with --short) `arap bench` on igea with a thread budget of 1, 2, 4, 8 and 16
# (the factorization in that many partitions: the README's scaling table). Progress goes to
# stderr; stdout is one JSON object with the device's name and every figure.
#
#   scripts/device-check.sh [--short] [--build DIR]
#
# --short: indorelax only, fewer repetitions, no 1M mesh; what CI runs on lavapipe.
# Another device than the default: ARAP_VULKAN_DEVICE=<name substring>; lavapipe on a machine
# with a GPU: VK_DRIVER_FILES=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json. The meshes come from
# $ARAP_SHARED_DIR, else ../shared.
set -euo pipefail
cd "$(dirname "$0")/.."

short=0
build=build-device
while [ $# -gt 0 ]; do
  case "$1" in
    --short) short=1 ;;
    --build) build="$2"; shift ;;
    *) echo "usage: scripts/device-check.sh [--short] [--build DIR]" >&2; exit 2 ;;
  esac
  shift
done

shared="${ARAP_SHARED_DIR:-$(cd .. && pwd)/shared}"
if [ ! -d "$shared/meshes" ]; then
  echo "device-check: no shared data at $shared" >&2
  exit 2
fi
jobs=$(nproc)
log() { echo "device-check: $*" >&2; }

log "building ($build, Release)"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$build" -j"$jobs" --target gpu_tests gpu_bench arap > /dev/null

log "GPU tests"
tests=passed
(cd "$build" && ctest -L gpu --output-on-failure --timeout 900 >&2) || tests=failed

log "gpu_bench"
meshes=("$shared/meshes/indorelax.obj")
bench_args=(--reps 10 --iterations 10)
if [ "$short" = 1 ]; then
  bench_args=(--reps 5 --iterations 5)
else
  meshes+=("$shared/meshes/igea.obj")
  bench_args+=(--tube 1000000)
fi
bench=$("$build/bench/gpu/gpu_bench" "${meshes[@]}" "${bench_args[@]}")

log "headless render"
render_mesh="$shared/meshes/igea.obj"
[ "$short" = 1 ] && render_mesh="$shared/meshes/indorelax.obj"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
render=$("$build/engine/apps/arap" render "$render_mesh" -o "$out/render.png" --width 1280 \
  --height 800 --timings 10)
[ -s "$out/render.png" ] || { log "arap render wrote no image"; render='null'; }

# Factorization (cold and another constrained set) and iteration against the thread budget.
scaling='null'
if [ "$short" = 0 ]; then
  log "arap bench --threads 1..16 (igea)"
  scaling='{'
  for threads in 1 2 4 8 16; do
    "$build/engine/apps/arap" bench "$shared/meshes/igea.obj" --iterations 10 --factorizations 5 \
      --plain-limit 1 --accel-limit 1 --multires off --backend cpu --threads "$threads" \
      -o "$out/threads-$threads.json" > /dev/null
    [ "$threads" = 1 ] || scaling+=','
    scaling+="\"$threads\": $(cat "$out/threads-$threads.json")"
  done
  scaling+='}'
fi

device=$(printf '%s\n' "$bench" | sed -n 's/^  "device": \(".*"\),\{0,1\}$/\1/p' | head -n 1)
printf '{\n"device": %s,\n"short": %s,\n"gpu_tests": "%s",\n"gpu_bench": %s,\n"render": %s,\n"threads": %s\n}\n' \
  "${device:-null}" "$([ "$short" = 1 ] && echo true || echo false)" "$tests" "$bench" "$render" \
  "$scaling"
[ "$tests" = passed ]
