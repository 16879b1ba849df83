#!/usr/bin/env bash
# Builds the fuzz targets (tests/fuzz) with clang 16, libFuzzer, AddressSanitizer and
# UndefinedBehaviorSanitizer in their own build folder, and fuzzes each one, one line per target:
#   fuzz_cdr         1000000 execs  corpus 412 (1.3 MiB)  cov 3012  ft 9876  crashes 0  (412 s)
# Usage: deploy/fuzz.sh [--seconds N | --minutes N | --runs N] [--jobs J] [--targets cdr,mcap,...]
#   --seconds 15 (the default) is CI's short pass (deploy/test.sh); --runs 1000000 the campaign of
#   tests/fuzz/README.md. --jobs: targets fuzzed at once (default 1; each is one process).
# Each target's corpus grows in <fuzz build>/corpus/<target>, seeded from tests/fuzz/corpus/<target>
# and tests/fuzz/regressions/<target>, and kept from one call to the next. A crash's input goes to
# <fuzz build>/crashes/<target>/ (the line says where; findings of earlier calls stay there, only
# this call's count) and the script exits 1.
# VANTAGE_FUZZ_BUILD_DIR (default: the build folder's name + "-fuzz", build-fuzz), VANTAGE_JOBS (build jobs),
# VANTAGE_CLANG (default clang-16).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
fuzz_build=${VANTAGE_FUZZ_BUILD_DIR:-${VANTAGE_BUILD_DIR:-$root/build}-fuzz}
jobs=${VANTAGE_JOBS:-$(nproc)}
clang=${VANTAGE_CLANG:-clang-16}
limit=(-max_total_time=15)
limit_text="15 s"
parallel=1
targets=(cdr map_delta map_snapshot octomap scene urdf mcap scip ply pcd)
while [ $# -gt 0 ]; do
  case $1 in
    --seconds) limit=(-max_total_time="$2"); limit_text="$2 s"; shift 2 ;;
    --minutes) limit=(-max_total_time=$(($2 * 60))); limit_text="$2 min"; shift 2 ;;
    --runs) limit=(-runs="$2"); limit_text="$2 runs"; shift 2 ;;
    --jobs) parallel=$2; shift 2 ;;
    --targets) IFS=, read -r -a targets <<<"$2"; shift 2 ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) echo "fuzz.sh: unknown option '$1' (--help lists them)" >&2; exit 2 ;;
  esac
done
for t in "${targets[@]}"; do
  [ -f "$root/tests/fuzz/fuzz_$t.cpp" ] || { echo "fuzz.sh: no fuzz target '$t' (tests/fuzz/fuzz_$t.cpp)" >&2; exit 2; }
done

step_total=${VANTAGE_STEP_TOTAL:-3}
# shellcheck source=steps.sh
. "$root/deploy/steps.sh"
steps_logs="$fuzz_build/logs"

# -O1 -g: the usual fuzzing trade of speed against readable reports. UBSan findings abort (no
# recovery), so they count as crashes. clang 16 reports __cpp_concepts as 201907 although it has
# what libstdc++ 12's <expected> needs behind 202002 (conditionally trivial special members).
flags="-O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all"
flags+=" -U__cpp_concepts -D__cpp_concepts=202002L -Wno-builtin-macro-redefined"
step "configuring the fuzz build ($clang, ASan, UBSan, into $fuzz_build)" cmake \
  cmake -S "$root" -B "$fuzz_build" -G Ninja -DCMAKE_BUILD_TYPE=Fuzz -DVANTAGE_FUZZ=ON \
  -DVANTAGE_BUILD_BENCHMARKS=OFF -DCMAKE_C_COMPILER="$clang" -DCMAKE_CXX_COMPILER="${clang/clang/clang++}" \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags"
fuzz_targets=()
for t in "${targets[@]}"; do fuzz_targets+=("fuzz_$t"); done
step "building ${#targets[@]} fuzz targets ($jobs jobs)" build cmake --build "$fuzz_build" -j "$jobs" --target "${fuzz_targets[@]}"

step_index=$((step_index + 1))
printf '[%d/%d] fuzzing %d targets, %s each, %d at a time (logs: %s/logs/fuzz_<target>.log)\n' \
  "$step_index" "$step_total" "${#targets[@]}" "$limit_text" "$parallel" "$fuzz_build"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
# Reports with function names and lines (Debian's clang 16 comes without a symbolizer of its own).
for s in /usr/lib/llvm-16/bin/llvm-symbolizer /usr/bin/llvm-symbolizer; do
  if [ -z "${ASAN_SYMBOLIZER_PATH:-}" ] && [ -x "$s" ]; then export ASAN_SYMBOLIZER_PATH=$s; fi
done
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$root/tests/fuzz/lsan.supp}

fuzz_one() {
  local t=$1 corpus="$fuzz_build/corpus/$1" crashes="$fuzz_build/crashes/$1" log="$fuzz_build/logs/fuzz_$1.log"
  mkdir -p "$corpus" "$crashes"
  local dirs=("$corpus")
  for d in "$root/tests/fuzz/corpus/$t" "$root/tests/fuzz/regressions/$t"; do [ -d "$d" ] && dirs+=("$d"); done
  local start=$SECONDS rc=0 marker="$fuzz_build/logs/fuzz_$1.started"
  touch "$marker"  # findings of this call are the files newer than it (earlier ones stay)
  # rss/malloc limits: an input that makes a decoder allocate more than 2 GiB is a finding.
  "$fuzz_build/bin/fuzz_$t" "${limit[@]}" -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=30 \
    -print_final_stats=1 -artifact_prefix="$crashes/" "${dirs[@]}" >"$log" 2>&1 || rc=$?
  local execs cov ft files bytes found
  execs=$(sed -n -e 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  cov=$(grep -a -o 'cov: [0-9]*' "$log" | tail -n 1 | cut -d' ' -f2)
  ft=$(grep -a -o 'ft: [0-9]*' "$log" | tail -n 1 | cut -d' ' -f2)
  files=$(find "$corpus" -type f | wc -l)
  bytes=$(du -sb "$corpus" | cut -f1)
  # crash-, leak-, timeout-, oom-: findings (slow-unit- files are only slow; they are left out)
  found=$(find "$crashes" -type f -newer "$marker" \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) | wc -l)
  local line
  line=$(printf '%-18s %9s execs  corpus %5d (%s KiB)  cov %5s  ft %6s  crashes %d  (%d s)' "fuzz_$t" "${execs:-?}" \
    "$files" "$((bytes / 1024))" "${cov:-?}" "${ft:-?}" "$found" "$((SECONDS - start))")
  if [ "$rc" -ne 0 ] || [ "$found" -ne 0 ]; then
    line+="  FAILED (exit $rc; inputs in $crashes, log $log)"
    echo "$line"
    grep -m 3 -E '^(==[0-9]+==ERROR|SUMMARY|.*runtime error)' "$log" | sed 's/^/    | /' || true
    return 1
  fi
  echo "$line"
}

mkdir -p "$fuzz_build/logs"
failed=0
running=0
for t in "${targets[@]}"; do
  if [ "$running" -ge "$parallel" ]; then
    wait -n || failed=1
    running=$((running - 1))
  fi
  fuzz_one "$t" &
  running=$((running + 1))
done
while [ "$running" -gt 0 ]; do
  wait -n || failed=1
  running=$((running - 1))
done
exit "$failed"
