# Sourced by the deploy scripts (install_deps.sh, build.sh, run.sh, test.sh): one line per step on
# the terminal, e.g. "[2/4] installing 27 Debian packages ... done (3 min 10 s)", with each step's
# full output in a log file under the build folder's logs/; on failure, the step, its log and its
# last 20 lines. VANTAGE_VERBOSE=1 (run.sh and test.sh also take --verbose) shows all the output too.
# Scripts that call each other number their steps as one sequence (VANTAGE_STEP_INDEX, _TOTAL).

steps_logs="${VANTAGE_BUILD_DIR:-$root/build}/logs"
step_index=${VANTAGE_STEP_INDEX:-0}

# "12 s", "3 min 10 s"
steps_elapsed() {
  local s=$1
  if [ "$s" -ge 60 ]; then printf '%d min %d s' $((s / 60)) $((s % 60)); else printf '%d s' "$s"; fi
}

# step LABEL LOG_NAME COMMAND [ARGS...]: runs the command as one step, its output to logs/LOG_NAME.log.
step() {
  local label=$1 log="$steps_logs/$2.log"
  shift 2
  step_index=$((step_index + 1))
  mkdir -p "$steps_logs"
  local start=$SECONDS rc=0
  if [ "${VANTAGE_VERBOSE:-0}" = 1 ]; then
    printf '[%d/%d] %s (log: %s)\n' "$step_index" "$step_total" "$label" "$log"
    set +e
    "$@" 2>&1 | tee "$log"
    rc=${PIPESTATUS[0]}
    set -e
  else
    printf '[%d/%d] %s ... ' "$step_index" "$step_total" "$label"
    set +e
    "$@" >"$log" 2>&1
    rc=$?
    set -e
  fi
  if [ "$rc" -eq 0 ]; then
    printf 'done (%s)\n' "$(steps_elapsed $((SECONDS - start)))"
    return 0
  fi
  printf 'FAILED\n'
  {
    printf '%s: step %d/%d, %s, failed (exit code %d). Its whole output is in %s; the last 20 lines:\n' \
      "$(basename "$0")" "$step_index" "$step_total" "$label" "$rc" "$log"
    tail -n 20 "$log" | sed 's/^/  | /'
  } >&2
  exit "$rc"
}

# note LABEL: a step with nothing to do ("[1/4] Debian packages: all 33 present").
note() {
  step_index=$((step_index + 1))
  printf '[%d/%d] %s\n' "$step_index" "$step_total" "$1"
}
