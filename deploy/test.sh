#!/usr/bin/env bash
# The README's test command: installs the dependencies, builds, and runs the whole test suite
# (unit, dds, system, fuzz, flood and the short benchmark checks) after a short fuzzing pass of every
# fuzz target (deploy/fuzz.sh). Extra arguments go to ctest.
# One line per setup step, the full output in <build>/logs/; --verbose (or VANTAGE_VERBOSE=1) shows
# it all. ctest's own output is always shown (CI reads its summary).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
args=()
for a in "$@"; do
  if [ "$a" = --verbose ]; then export VANTAGE_VERBOSE=1; else args+=("$a"); fi
done
build=${VANTAGE_BUILD_DIR:-$root/build}
# The fuzz pass (deploy/fuzz.sh: a clang build of the fuzz targets, 10 s each, two at a time);
# VANTAGE_SKIP_FUZZ=1 leaves it out. The regressions replay in ctest either way (label fuzz).
fuzz=1
[ "${VANTAGE_SKIP_FUZZ:-0}" = 1 ] && fuzz=0
export VANTAGE_STEP_TOTAL=$((5 + 3 * fuzz))
VANTAGE_STEP_INDEX=0 "$root/deploy/install_deps.sh"
VANTAGE_STEP_INDEX=2 "$root/deploy/build.sh"
if [ "$fuzz" = 1 ]; then
  VANTAGE_STEP_INDEX=4 "$root/deploy/fuzz.sh" --seconds 10 --jobs 2
fi
echo "[$VANTAGE_STEP_TOTAL/$VANTAGE_STEP_TOTAL] running the tests (ctest)"
exec ctest --test-dir "$build" --output-on-failure -j "${VANTAGE_TEST_JOBS:-2}" "${args[@]}"
