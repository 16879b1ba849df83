#!/usr/bin/env bash
# Configures and builds Vantage (Release) into ./build, using both cores. Safe to run repeatedly.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${VANTAGE_BUILD_DIR:-$root/build}
jobs=${VANTAGE_JOBS:-$(nproc)}
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release ${VANTAGE_CMAKE_ARGS:-}
cmake --build "$build" -j "$jobs"
