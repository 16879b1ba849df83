#!/usr/bin/env bash
# The browser test's run folder: the system test's short bunny run copied when it has run (its
# recording and logs left out), else a 3-view bunny run of its own; then its report, written by
# this build's vantage_report.
#   prepare.sh BIN_DIR SYSTEM_RUN_DIR OUT_DIR
set -euo pipefail
bin=$1 system_run=$2 out=$3
rm -rf "$out"
if [ -f "$system_run/run.json" ] && [ -f "$system_run/processes.json" ] && [ -d "$system_run/model" ]; then
  echo "prepare.sh: the system test's run $system_run"
  mkdir -p "$out"
  for f in run.json processes.json map.bt model; do
    [ -e "$system_run/$f" ] && cp -r "$system_run/$f" "$out/"
  done
else
  echo "prepare.sh: no system test run at $system_run: a 3-view bunny run of its own"
  "$bin/vantage_launch" --scene bunny --max-views 3 --no-record --no-report --out "$out"
fi
"$bin/vantage_report" --run-dir "$out"
