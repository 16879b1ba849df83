#!/usr/bin/env bash
# The README's test command: installs the dependencies, builds, and runs the whole test suite
# (unit, dds, system and the short benchmark checks). Extra arguments go to ctest.
# One line per setup step, the full output in <build>/logs/; --verbose (or VANTAGE_VERBOSE=1) shows
# it all. ctest's own output is always shown (CI reads its summary).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
args=()
for a in "$@"; do
  if [ "$a" = --verbose ]; then export VANTAGE_VERBOSE=1; else args+=("$a"); fi
done
build=${VANTAGE_BUILD_DIR:-$root/build}
export VANTAGE_STEP_TOTAL=5
VANTAGE_STEP_INDEX=0 "$root/deploy/install_deps.sh"
VANTAGE_STEP_INDEX=2 "$root/deploy/build.sh"
echo "[5/5] running the tests (ctest)"
exec ctest --test-dir "$build" --output-on-failure -j "${VANTAGE_TEST_JOBS:-2}" "${args[@]}"
