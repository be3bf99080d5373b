#!/usr/bin/env bash
# run_fuzzer.sh FUZZER SECONDS WORKDIR DICT|- SEED_FOLDER...
# One bounded libFuzzer run: a fresh corpus in WORKDIR/corpus (new inputs go
# there, never into the seed folders), crash inputs in WORKDIR/artifacts.
# Prints the number of executions; exits non-zero when the fuzzer found a
# crash, a leak, a timeout or an out-of-memory.
set -euo pipefail
fuzzer=$1 seconds=$2 work=$3 dict=$4
shift 4
rm -rf "$work/corpus"
mkdir -p "$work/corpus" "$work/artifacts"
args=(-max_total_time="$seconds" -print_final_stats=1 -timeout=10 -rss_limit_mb=2048
      -artifact_prefix="$work/artifacts/")
[ "$dict" != - ] && args+=(-dict="$dict")
# Symbolized reports (and LeakSanitizer suppressions by function name, see
# lsan_openvdb.supp) need LLVM's symbolizer (Debian: llvm-15).
export ASAN_SYMBOLIZER_PATH=${ASAN_SYMBOLIZER_PATH:-/usr/lib/llvm-15/bin/llvm-symbolizer}
seeds=()
for s in "$@"; do [ -d "$s" ] && seeds+=("$s"); done
status=0
"$fuzzer" "${args[@]}" "$work/corpus" "${seeds[@]}" > "$work/log.txt" 2>&1 || status=$?
grep -E "^(INFO: seed corpus|#[0-9]+[[:space:]]+(INITED|DONE))|stat::number_of_executed_units|stat::new_units_added" "$work/log.txt" || true
if [ "$status" -ne 0 ]; then
  echo "$(basename "$fuzzer"): exit status $status; the log ($work/log.txt) ends:"
  tail -n 60 "$work/log.txt"
  ls -l "$work/artifacts"
fi
exit "$status"
