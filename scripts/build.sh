#!/usr/bin/env bash
# Installs the Debian dependencies (as root, via sudo when needed) and builds the release preset.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "$(id -u)" -eq 0 ]; then scripts/install_deps.sh; else sudo scripts/install_deps.sh; fi
cmake --preset release >/dev/null
cmake --build --preset release
