#!/usr/bin/env bash
# Command two: set up, build, and run every test of the default preset. Each part's time goes to stderr.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
took() { echo "=== $1: $(( $(date +%s) - start )) s since the start" >&2; }
scripts/setup.sh
took "set-up (packages)"
cmake --preset default >/dev/null
cmake --build --preset default
took "build"
ctest --preset default "$@"
took "tests"
