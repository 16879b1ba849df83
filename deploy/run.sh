#!/usr/bin/env bash
# The README's main command: installs the dependencies, builds, and runs the full autonomous
# modelling run on a scene (default: bunny) with every service its own process. Extra arguments
# go to the launcher (see `build/bin/vantage_launch --help`), e.g. --scene chair.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/install_deps.sh"
"$root/deploy/build.sh"
build=${VANTAGE_BUILD_DIR:-$root/build}
exec "$build/bin/vantage_launch" "$@"
