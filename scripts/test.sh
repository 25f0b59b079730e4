#!/usr/bin/env bash
# Quick start (2): install, build and run the whole test suite. Extra arguments go to ctest
# (e.g. -L core, -R Tracker).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
ctest --preset release -j2 "$@"
