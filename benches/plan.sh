#!/usr/bin/env bash
# `glidelab plan` timed as a user runs it, whole process: 10 trials for the demo's small wing set
# over 30 x 30 candidate settings in the demo's tank (datasets/demo.toml's camera and tank, no
# existing trials, so nothing is read but the spec), each criterion. Each command runs 3 times
# and its shortest time counts: benches/plan.sh [GLIDELAB] (default target/debug/glidelab, what
# `make build` makes). The issue's goal is under 10 s on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/debug/glidelab}
for criterion in a d e; do
  best=""
  for _ in 1 2 3; do
    s=$(date +%s.%N)
    "$bin" -q plan --glider datasets/gliders/reference-miniature.toml --wing small --spec datasets/demo.toml \
      --m0 10g:40g:30 --rp1 2mm:12mm:30 --trials 10 --criterion $criterion >/dev/null
    e=$(date +%s.%N)
    best=$(awk -v a="${best:-1e9}" -v s="$s" -v e="$e" 'BEGIN { b = e - s; print (b < a ? b : a) }')
  done
  printf 'plan, 10 trials over 30 x 30 candidates, criterion %s: %.2f s (shortest of 3, %s cores)\n' "$criterion" "$best" "$(nproc)"
done
