#!/usr/bin/env bash
# Installs the Debian 12 packages twinrig needs, when they are missing. Idempotent; prints nothing
# when everything is installed. Usage: scripts/setup.sh [--no-sim] [--fuzz]
#   --no-sim   only what perception/ and control/ need (no MuJoCo, no OSMesa)
#   --fuzz     also clang and its libFuzzer runtime, for the fuzz preset (docs/fuzzing.md)
set -euo pipefail

build=(g++ cmake ninja-build pkg-config ccache git)
core=(libeigen3-dev libopencv-dev libpng-dev libjpeg-dev libpcl-dev liburdfdom-dev libgtest-dev libgmock-dev libcli11-dev nlohmann-json3-dev
      libfreenect-dev libfreenect-bin libopenni2-dev)  # devices/: optional at build time, installed so CI builds them (-bin: fakenect-record)
sim=(libmujoco-dev libqhull-dev libosmesa6-dev libegl-dev libegl-mesa0 libgl-dev libyaml-cpp-dev libbenchmark-dev libnlopt-cxx-dev
     slurm-wlm munge jq)  # the Slurm sweep test (tests/scenarios/slurm_test.sh) runs a private cluster

fuzz=(clang-14 libclang-rt-14-dev)

with_sim=1 with_fuzz=0
for arg in "$@"; do
  case "$arg" in
    --no-sim) with_sim=0 ;;
    --fuzz) with_fuzz=1 ;;
    *) echo "setup: unknown option '$arg' (expected --no-sim or --fuzz)" >&2; exit 2 ;;
  esac
done
wanted=("${build[@]}" "${core[@]}")
[ $with_sim -eq 0 ] || wanted+=("${sim[@]}")
[ $with_fuzz -eq 0 ] || wanted+=("${fuzz[@]}")

missing=()
for p in "${wanted[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "setup: installing ${missing[*]}" >&2
sudo=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done" >&2
