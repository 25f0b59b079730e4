#!/usr/bin/env bash
# Quick start (1): install, build and run the main job — the `default` study (bench/default.json)
# on the default scene: simulate, emulate, track, sample, train, evaluate; results in
# results/default/ (results.json, report.md, plots). Extra arguments go to `evtraj bench`.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
build/bench/evtraj bench --config bench/default.json "$@"
