#!/usr/bin/env bash
# Fuzzes the case-file parser and validator (fuzz/fuzz_case.cpp) with libFuzzer.
#   tools/fuzz.sh BUILD_DIR [SECONDS]      (make test calls it with build-sanitize, 60 s)
# First every kept crash reproducer (fuzz/crashes/) and every corpus input (fuzz/corpus/case/)
# is replayed once: a fixed bug stays fixed. Then SECONDS of new fuzzing from the corpus; new
# interesting inputs go to a scratch directory under BUILD_DIR (fold them into the kept
# corpus with FUZZ_MERGE=1), and a crash leaves its input in fuzz/crashes/ to be committed
# with the fix.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
build=${1:?usage: tools/fuzz.sh BUILD_DIR [SECONDS]}
seconds=${2:-60}
fuzzer=$build/fuzz_case
corpus=$top/fuzz/corpus/case
crashes=$top/fuzz/crashes
[ -x "$fuzzer" ] || { echo "fuzz.sh: $fuzzer not built (configure with -DCENTRIDEM_FUZZ=ON)" >&2; exit 2; }
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

replay=()
for f in "$crashes"/* "$corpus"/*; do
  [ -f "$f" ] && [ "$(basename "$f")" != README.md ] && replay+=("$f")
done
echo "fuzz: replaying ${#replay[@]} kept inputs"
"$fuzzer" -runs=0 "${replay[@]}" > "$build/fuzz-replay.log" 2>&1 || { tail -40 "$build/fuzz-replay.log" >&2; exit 1; }

scratch=$build/fuzz-corpus
mkdir -p "$scratch"
echo "fuzz: $seconds s of new inputs (log: $build/fuzz.log)"
if ! "$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
     -artifact_prefix="$crashes/" "$scratch" "$corpus" > "$build/fuzz.log" 2>&1; then
  tail -60 "$build/fuzz.log" >&2
  echo "fuzz: the parser failed on an input, kept in $crashes/ (add it to git with the fix)" >&2
  exit 1
fi
grep -E "^stat::(number_of_executed_units|new_units_added)" "$build/fuzz.log" || true
if [ "${FUZZ_MERGE:-0}" = 1 ]; then
  "$fuzzer" -merge=1 "$corpus" "$scratch" > "$build/fuzz-merge.log" 2>&1
  echo "fuzz: merged new inputs into $corpus"
fi
