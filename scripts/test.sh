#!/usr/bin/env bash
# The test suite on a fresh Debian 12 machine: installs what is missing, builds, runs every test
# (CTest), then runs the CPU tests again in an AddressSanitizer + UBSan build, then fuzzes.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
jobs=$(nproc)

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j"$jobs"
(cd build && ctest --output-on-failure -j"$jobs" --timeout 900)
scripts/device-check.sh --short --build build  # lavapipe: GPU tests, gpu_bench, a render (JSON)

# The sanitizer build leaves Vulkan out: lavapipe's own allocations are not ours to check.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DARAP_SANITIZE=ON \
  -DARAP_BUILD_BENCH=OFF -DCMAKE_DISABLE_FIND_PACKAGE_Vulkan=ON > /dev/null
cmake --build build-asan -j"$jobs"
(cd build-asan && ctest --output-on-failure -j"$jobs" --timeout 900)

# Fuzzing: every target for 45 s from the seed corpora and past regressions (fuzz/run.sh), in a
# clang build instrumented for libFuzzer with ASan + UBSan that compiles only the library.
cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DARAP_FUZZ=ON -DARAP_BUILD_TESTS=OFF -DARAP_BUILD_BENCH=OFF \
  -DCMAKE_DISABLE_FIND_PACKAGE_Vulkan=ON > /dev/null
cmake --build build-fuzz -j"$jobs" --target fuzz_all
fuzz/run.sh build-fuzz 45
