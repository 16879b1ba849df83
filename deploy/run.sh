#!/usr/bin/env bash
# The README's main command: installs the dependencies, builds, and runs the full autonomous
# modelling run on a scene (default: bunny) with every service its own process. Extra arguments
# go to the launcher (see `build/bin/vantage_launch --help`), e.g. --scene chair.
# One line per setup step, the full output in <build>/logs/; --verbose (or VANTAGE_VERBOSE=1) shows it all.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
args=()
for a in "$@"; do
  if [ "$a" = --verbose ]; then export VANTAGE_VERBOSE=1; else args+=("$a"); fi
done
build=${VANTAGE_BUILD_DIR:-$root/build}
export VANTAGE_STEP_TOTAL=4
VANTAGE_STEP_INDEX=0 "$root/deploy/install_deps.sh"
VANTAGE_STEP_INDEX=2 "$root/deploy/build.sh"
exec "$build/bin/vantage_launch" "${args[@]}"
