#!/usr/bin/env bash
# Configures and builds Vantage (Release) into ./build, using both cores. Safe to run repeatedly.
# One line per step; cmake's and ninja's output goes to <build>/logs/ (deploy/steps.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${VANTAGE_BUILD_DIR:-$root/build}
jobs=${VANTAGE_JOBS:-$(nproc)}
step_total=${VANTAGE_STEP_TOTAL:-2}
# shellcheck source=steps.sh
. "$root/deploy/steps.sh"
# VANTAGE_CMAKE_ARGS is split into words on purpose (several -D options).
# shellcheck disable=SC2086
step "configuring (cmake, Release, into $build)" cmake cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release ${VANTAGE_CMAKE_ARGS:-}
step "building ($jobs jobs)" build cmake --build "$build" -j "$jobs"
