#!/usr/bin/env bash
# Runs every test: sets up and builds first (scripts/setup.sh), then CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"
