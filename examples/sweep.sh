#!/usr/bin/env bash
# The paper's acceleration sweep (10 and 100 m/s^2 along X and along Y) as one table of
# acceleration against feasible fraction and tensions. Runs the cases in parallel with
# GNU parallel or xargs -P when present, one after another otherwise.
#
#   examples/sweep.sh [CONFIG] [OUT.csv]      (defaults: configs/paper.toml, sweep.csv)
set -euo pipefail
config=${1:-configs/paper.toml}
out=${2:-sweep.csv}
bin=${CDPR_WFW:-cdpr-wfw}
command -v "$bin" >/dev/null || bin="cargo run --release --quiet --"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cases=("10,0,0" "100,0,0" "0,10,0" "0,100,0")

run_case() { # ACCEL: writes $work/ACCEL.json
  $bin analyze "$config" --accel "$1" --quiet -o "$work/$1.csv" --summary "$work/$1.json"
}
export -f run_case
export bin config work

if command -v parallel >/dev/null; then
  parallel run_case ::: "${cases[@]}"
elif xargs -P 2 </dev/null >/dev/null 2>&1; then
  printf '%s\n' "${cases[@]}" | xargs -P "$(nproc 2>/dev/null || echo 2)" -I{} bash -c 'run_case "$@"' _ {}
else
  for a in "${cases[@]}"; do run_case "$a"; done
fi

# One row per case, read from the JSON summaries (python3 if present, else grep).
{
  echo "acceleration,points,feasible,feasible_fraction,max_tension,mean_max_tension"
  for a in "${cases[@]}"; do
    j="$work/$a.json"
    field() { grep -m1 "\"$1\"" "$j" | sed 's/.*: *//; s/,$//'; }
    value=$(grep -A1 '"max_tension": {' "$j" | grep '"value"' | sed 's/.*: *//; s/,$//')
    echo "\"$a\",$(field points),$(field feasible),$(field feasible_fraction),${value:-},$(field mean_max_tension)"
  done
} >"$out"
cat "$out"
