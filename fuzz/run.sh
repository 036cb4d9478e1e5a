#!/usr/bin/env bash
# Runs fuzz targets for a bounded time each, from the seed corpora plus every past regression.
#   fuzz/run.sh BUILD_DIR [SECONDS_PER_TARGET] [TARGET...]
# BUILD_DIR is a build configured with -DARAP_FUZZ=ON and built with `--target fuzz_all`.
# Inputs found to be new are kept in BUILD_DIR/fuzz-work/corpus/TARGET for the next run; an input
# that breaks a target is saved under BUILD_DIR/fuzz-work/artifacts/ and fails the run: fix the
# defect, then copy the input into fuzz/regressions/TARGET/ so that CTest replays it from then on.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=$(cd "${1:?usage: fuzz/run.sh BUILD_DIR [SECONDS] [TARGET...]}" && pwd)
seconds=${2:-45}
shift $(($# < 2 ? $# : 2))
targets=("$@")
if [ "${#targets[@]}" -eq 0 ]; then targets=(obj ply off stl medit gmsh tetgen scenario script); fi
shared=${ARAP_SHARED_DIR:-$here/../../shared}
work=$build/fuzz-work
export LSAN_OPTIONS="suppressions=$here/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
mkdir -p "$work/artifacts"
"$build/fuzz/fuzz_make_seeds" "$work/seeds" "$here/.." "$shared" > /dev/null

status=0
for target in "${targets[@]}"; do
  exe=$build/fuzz/fuzz_$target
  if [ ! -x "$exe" ]; then
    echo "fuzz $target: not built, skipped"
    continue
  fi
  mkdir -p "$work/corpus/$target" "$here/regressions/$target"
  log=$work/$target.log
  start=$(date +%s)
  # -timeout: an input slower than this is a hang; -max_len keeps mutations near seed size.
  if "$exe" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=16384 \
      -print_final_stats=1 -artifact_prefix="$work/artifacts/$target-" \
      "$work/corpus/$target" "$work/seeds/$target" "$here/regressions/$target" > "$log" 2>&1; then
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
    echo "fuzz $target: ${runs:-?} inputs in $(($(date +%s) - start)) s, no failure"
  else
    echo "fuzz $target: FAILED; the input is in $work/artifacts/ ($target-*). Log tail:"
    tail -n 40 "$log"
    status=1
  fi
done
exit "$status"
