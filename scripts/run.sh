#!/usr/bin/env bash
# Quick start (1): install, build and run the main job on the default scene.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
build/bench/evtraj simulate --scene scenes/icub_table.json --count 500 --seed 1 --out out/default/sim "$@"
