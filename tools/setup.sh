#!/usr/bin/env bash
# Installs every Debian package hullcap needs (idempotent), then configures and
# builds. Usage: tools/setup.sh [--build-dir DIR] [--type Release|Debug|...]
#                               [--sanitize address|thread|none] [--no-build]
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="$here/build"
build_type=Release
sanitize=none
do_build=1
extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build-dir) build_dir="$2"; shift 2 ;;
    --type) build_type="$2"; shift 2 ;;
    --sanitize) sanitize="$2"; shift 2 ;;
    --no-build) do_build=0; shift ;;
    -D*) extra+=("$1"); shift ;;
    *) echo "setup.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done

packages=(
  build-essential cmake ninja-build pkg-config git
  libtbb-dev libeigen3-dev libopencv-dev
  libegl-dev libgles-dev libgl-dev libegl-mesa0 libgl1-mesa-dri
  libv4l-dev v4l-utils
  nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libturbojpeg0-dev
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -gt 0 ]]; then
  sudo_cmd=()
  [[ $(id -u) -ne 0 ]] && sudo_cmd=(sudo)
  echo "setup.sh: installing ${missing[*]}"
  "${sudo_cmd[@]}" apt-get update
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
fi

[[ $do_build -eq 1 ]] || exit 0

cmake -S "$here" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE="$build_type" \
  -DHULLCAP_SANITIZE="$sanitize" "${extra[@]}"
cmake --build "$build_dir" -j"$(nproc)"
