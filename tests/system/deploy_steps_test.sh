#!/usr/bin/env bash
# deploy/steps.sh, what every deploy script prints: one line per step with its time, the step's
# whole output in <build>/logs/<name>.log, and on failure the step, its log, its last 20 lines and
# its exit code; VANTAGE_VERBOSE=1 shows the output too.
set -uo pipefail
source_dir=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
check() {  # check DESCRIPTION COMMAND...: counts a failure when the command fails
  if ! "${@:2}"; then echo "FAILED: $1" >&2; failures=$((failures + 1)); fi
}

cat >"$tmp/script.sh" <<SCRIPT
#!/usr/bin/env bash
set -euo pipefail
root="$source_dir"
VANTAGE_BUILD_DIR="$tmp/build"
step_total=3
. "$source_dir/deploy/steps.sh"
chatty() { for i in \$(seq 1 30); do echo "output line \$i"; done; }
failing() { chatty; echo "the real reason" >&2; return 3; }
note "nothing to do here"
step "a chatty step" chatty chatty
step "a failing step" failing failing
echo "not reached"
SCRIPT
chmod +x "$tmp/script.sh"

"$tmp/script.sh" >"$tmp/out" 2>"$tmp/err"
code=$?
check "exit code of the failing step (3), got $code" test "$code" -eq 3
check "three lines, one per step" test "$(wc -l <"$tmp/out")" -eq 3
check "a step with nothing to do" test "$(sed -n 1p "$tmp/out")" = "[1/3] nothing to do here"
check "a step done, with its time" grep -qxE '\[2/3\] a chatty step \.\.\. done \([0-9]+ s\)' "$tmp/out"
check "a step failed" test "$(sed -n 3p "$tmp/out")" = "[3/3] a failing step ... FAILED"
check "the failure names the step, its log and its code" \
  grep -qF "script.sh: step 3/3, a failing step, failed (exit code 3). Its whole output is in $tmp/build/logs/failing.log; the last 20 lines:" "$tmp/err"
check "the last 20 lines, the reason last" test "$(tail -n 1 "$tmp/err")" = "  | the real reason"
check "20 lines of the log" test "$(grep -c '^  | ' "$tmp/err")" -eq 20
check "not line 11 (21st from the end)" bash -c "! grep -qx '  | output line 11' '$tmp/err'"
check "the whole output in the log" test "$(wc -l <"$tmp/build/logs/chatty.log")" -eq 30
check "the script stops at the failure" bash -c "! grep -q 'not reached' '$tmp/out'"

VANTAGE_VERBOSE=1 "$tmp/script.sh" >"$tmp/vout" 2>"$tmp/verr"
check "verbose shows the output" grep -qx "output line 30" "$tmp/vout"
check "verbose still logs" test "$(wc -l <"$tmp/build/logs/chatty.log")" -eq 30

if [ "$failures" -ne 0 ]; then
  echo "--- stdout"; cat "$tmp/out"; echo "--- stderr"; cat "$tmp/err"
  exit 1
fi
echo "deploy_steps_test: all checks passed"
