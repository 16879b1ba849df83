#!/usr/bin/env bash
# The README's test command: installs the dependencies, builds, and runs the whole test suite
# (unit, dds, system and the short benchmark checks).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/install_deps.sh"
"$root/deploy/build.sh"
build=${VANTAGE_BUILD_DIR:-$root/build}
ctest --test-dir "$build" --output-on-failure -j "${VANTAGE_TEST_JOBS:-2}" "$@"
