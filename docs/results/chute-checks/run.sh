#!/usr/bin/env bash
# The steady chute checks of issue 4 (docs/results/README.md quotes their numbers):
#   ng-N50            uniform 50 g, from rest (builds the packing shared by the others)
#   ng-N1             uniform 1 g, started from ng-N50's flowing state scaled by 1/sqrt(50)
#   centrifugal-N10   rotating frame without Coriolis, N = 10, log(R/H0) = 3
#   coriolis-N10      full rotating frame, N = 10, log(R/H0) = 3
# Usage: bash docs/results/chute-checks/run.sh [CASE ...]   (default: all, one after another)
# Rerunning it skips finished cases and resumes interrupted ones from their checkpoints.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/../../.." && pwd)
exe=${CENTRIDEM:-$top/build/centridem}
out=${OUT:-$here}
run() {  # name, overrides...: a finished case is kept, an interrupted one resumed
  local name=$1; shift
  if [ -f "$out/$name/summary.json" ]; then
    echo "$name: done"
  elif [ -f "$out/$name/checkpoint.bin" ]; then
    "$exe" run --resume "$out/$name" --checkpoint-interval 300 >> "$out/$name.log" 2>&1
  else
    "$exe" run "$here/base.toml" --out "$out/$name" --force --checkpoint-interval 300 "$@" > "$out/$name.log" 2>&1
  fi
}
cases=("$@")
[ ${#cases[@]} -gt 0 ] || cases=(ng-N50 centrifugal-N10 coriolis-N10 ng-N1)
for c in "${cases[@]}"; do
  case $c in
    ng-N50) run ng-N50 ;;
    ng-N1) run ng-N1 --set field.N=1 --set run.packing="$out/ng-N50/packing.bin" \
             --set run.start_state="$out/ng-N50/state.bin" --set run.start_velocity_scale=0.14142135623730950 \
             --set run.max_flow_time=3.0 --set run.steady_window=0.2 --set run.measure_time=0.6 ;;
    centrifugal-N10) run centrifugal-N10 --set field.scenario=centrifugal --set field.N=10 \
             --set run.packing="$out/ng-N50/packing.bin" ;;
    coriolis-N10) run coriolis-N10 --set field.scenario=centrifugal+coriolis --set field.N=10 \
             --set run.packing="$out/ng-N50/packing.bin" ;;
    *) echo "unknown case $c" >&2; exit 2 ;;
  esac
done
