#!/usr/bin/env bash
# Installs every Debian 12 package the build, the tests and the tools need. Idempotent, no prompts.
# Usage: scripts/setup.sh [--with-cgal]
set -euo pipefail
packages=(
  cmake g++ make pkg-config
  libeigen3-dev libsuitesparse-dev libmetis-dev libopenblas0-pthread
  libtinyobjloader-dev libassimp-dev nlohmann-json3-dev libcli11-dev libstb-dev
  libmeshoptimizer-dev
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers glslc glslang-tools spirv-tools
  libglfw3-dev libglm-dev libimgui-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  pybind11-dev python3-dev python3-numpy python3-pytest python3-distributed
  xvfb xauth
  fonts-dejavu-core
  tetgen gmsh
  clang libclang-rt-14-dev
)
# Opt-in extras that no target requires: --with-cgal adds CGAL (header only) for the peer
# benchmark in bench/cgal.
for arg in "$@"; do
  case "$arg" in
    --with-cgal) packages+=(libcgal-dev) ;;
    *) echo "setup.sh: unknown option '$arg' (known: --with-cgal)" >&2; exit 2 ;;
  esac
done
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
