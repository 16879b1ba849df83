#!/usr/bin/env bash
# Installs Vantage's build and run dependencies from Debian 12 packages only, then the npm packages
# of the reference-reader test (tests/mcap_reference), of the report's 3D view (three.js and
# esbuild, services/coordinator/report/web) and of the browser test (playwright-core,
# tests/browser), each pinned by its package-lock.json, into that folder's node_modules, never
# globally.
# Idempotent: packages already present are left alone. Runs as root or through sudo.
# One line per step; apt-get's and npm's output goes to <build>/logs/ (deploy/steps.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
step_total=${VANTAGE_STEP_TOTAL:-2}
# shellcheck source=steps.sh
. "$root/deploy/steps.sh"

packages=(
  build-essential cmake ninja-build pkg-config ccache git
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libeigen3-dev libpcl-dev liboctomap-dev libompl-dev libfcl-dev
  libembree-dev libassimp-dev liburdfdom-dev liburdfdom-headers-dev
  libyaml-cpp-dev libspdlog-dev libfmt-dev libcli11-dev libzstd-dev liblz4-dev libnanoflann-dev
  zlib1g-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  universal-ctags                   # tools/lint/lengths.py (function and file lengths, ctest lint_lengths)
  # the multi-host tests (tests/multihost): network namespaces, their driver, the units' check
  iproute2 python3 systemd
  cyclonedds-dev cyclonedds-tools   # the second DDS of tests/cyclone (idlc and libddsc)
  chromium fonts-dejavu-core        # the browser test of the run report (tests/browser), headless
  # the fuzz build (deploy/fuzz.sh, tests/fuzz): clang 16 with libFuzzer and the sanitizers' runtimes,
  # and its OpenMP (the configure step finds every library's dependencies)
  # (clang 14 cannot compile libstdc++ 12's std::expected: it lacks conditionally trivial members)
  clang-16 libclang-rt-16-dev libomp-16-dev
)

# Node.js runs the MCAP reference reader (tests/mcap_reference): Debian's nodejs and npm, unless a
# node and npm are already installed (e.g. NodeSource's nodejs, which carries its own npm and
# conflicts with Debian's npm package).
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  packages+=(nodejs npm)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

install_packages() {
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q && $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
}

if [ ${#missing[@]} -eq 0 ]; then
  note "Debian packages: all ${#packages[@]} present"
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "install_deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
    SUDO="sudo"
  fi
  step "installing ${#missing[@]} Debian packages" install_deps install_packages
fi

# npm ci leaves node_modules/.package-lock.json: reinstall only when the committed lock is newer.
# One step for the three folders (the deploy scripts number their steps as one sequence).
npm_folders=()
for folder in tests/mcap_reference services/coordinator/report/web tests/browser; do
  dir="$root/$folder"
  if [ ! -f "$dir/node_modules/.package-lock.json" ] || [ "$dir/package-lock.json" -nt "$dir/node_modules/.package-lock.json" ]; then
    npm_folders+=("$folder")
  fi
done
npm_install() {
  for folder in "${npm_folders[@]}"; do
    echo "== $folder"
    npm ci --prefix "$root/$folder" --ignore-scripts --no-audit --no-fund --loglevel=error
  done
}
if [ ${#npm_folders[@]} -gt 0 ]; then
  step "installing npm packages (${npm_folders[*]})" npm npm_install
else
  note "npm packages (the MCAP reference reader, the report's 3D view, the browser test): up to date"
fi
