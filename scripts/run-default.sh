#!/usr/bin/env bash
# Command one: set up, build, and run the default scenario with footage: the Barrett hand squeezes an
# elasto-plastic object three times under a Kinect and the material paper's perception classifies it.
# Output under renders/. Each part's time goes to stderr.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
took() { echo "=== $1: $(( $(date +%s) - start )) s since the start" >&2; }
scripts/setup.sh
took "set-up (packages)"
cmake --preset default >/dev/null
# Only what this command runs (the twinrig program and its libraries); command two builds the rest.
cmake --build --preset default --target twinrig
took "build"
build/default/twinrig run scenarios/squeeze_elasto_plastic.yaml --record "$@"
took "run"
