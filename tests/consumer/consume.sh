#!/usr/bin/env bash
# Installs the build tree into a temporary prefix, then configures, builds and runs the consumer project
# against it asking for one component, with MuJoCo hidden: perception and control alone must not need it.
# Usage: consume.sh <build dir> <component> <expected output>
set -euo pipefail
build=$1 component=$2 expected=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$(dirname "$0")" -B "$work/build" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DTWINRIG_CONSUMER_COMPONENTS="$component" -DCMAKE_DISABLE_FIND_PACKAGE_mujoco=ON >"$work/configure.log" 2>&1 ||
  { cat "$work/configure.log"; exit 1; }
cmake --build "$work/build" >"$work/build.log" 2>&1 || { cat "$work/build.log"; exit 1; }
out=$("$work/build/consumer")
[ "$out" = "$expected" ] || { echo "consumer printed '$out', expected '$expected'"; exit 1; }
# A component this install lacks, or an unknown one, is a clear configure error.
if cmake -S "$(dirname "$0")" -B "$work/bad" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" \
     -DTWINRIG_CONSUMER_COMPONENTS=nonsense >"$work/bad.log" 2>&1; then
  echo "an unknown component was accepted"; exit 1
fi
grep -q "unknown twinrig component 'nonsense'" "$work/bad.log" || { cat "$work/bad.log"; exit 1; }
echo "consumer of twinrig::$component: $out"
