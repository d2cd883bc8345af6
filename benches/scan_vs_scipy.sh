#!/usr/bin/env bash
# `glidelab scan` against SciPy's fsolve on the same steady-glide equations, whole process each
# (start-up, solving, writing the CSV), in one run: benches/scan_vs_scipy.sh [N] [GLIDELAB]
# N x N controls (default 300) over m0 in [-40, 40] g and r_p1 in [-10, 10] mm, the reference
# glider's large wing set. Each command runs 3 times and its shortest time counts. Needs python3
# with numpy and scipy (pip install numpy scipy); GLIDELAB defaults to target/debug/glidelab
# (what `make build` makes).
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-300}
bin=${2:-target/debug/glidelab}
glider=datasets/gliders/reference-miniature.toml
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

best() { # the shortest wall time of 3 runs of "$@", in seconds
  local b=""
  for _ in 1 2 3; do
    local s e
    s=$(date +%s.%N)
    "$@" >/dev/null
    e=$(date +%s.%N)
    b=$(python3 -c "print(min(float('${b:-inf}'), $e - $s))")
  done
  echo "$b"
}

g=$(best "$bin" -q scan --glider $glider --wing large --m0=-40g:40g:$n --rp1=-10mm:10mm:$n -o "$out/glidelab.csv")
cold=$(best python3 benches/scan_scipy.py $glider large -0.04:0.04:$n -0.01:0.01:$n "$out/scipy_cold.csv" --cold)
warm=$(best python3 benches/scan_scipy.py $glider large -0.04:0.04:$n -0.01:0.01:$n "$out/scipy_warm.csv")
python3 - "$n" "$g" "$cold" "$warm" "$out" <<'EOF'
import csv, sys
n, g, cold, warm, out = int(sys.argv[1]), *map(float, sys.argv[2:5]), sys.argv[5]
pairs = n * n
print(f"{n} x {n} controls, whole process, shortest of 3 runs")
print(f"  glidelab scan       {g:8.3f} s  {g / pairs * 1e6:7.2f} us per control pair")
print(f"  SciPy fsolve, cold  {cold:8.3f} s  {cold / pairs * 1e6:7.2f} us per control pair  ({cold / g:.1f}x glidelab's time)")
print(f"  SciPy fsolve, warm  {warm:8.3f} s  {warm / pairs * 1e6:7.2f} us per control pair  ({warm / g:.1f}x glidelab's time)")
# Where both found a stable glide, they must be the same glide.
def read(path):
    with open(path) as f:
        return list(csv.DictReader(f))
ours = {}
for r in read(f"{out}/glidelab.csv"):
    if r["stable"] == "true":
        ours.setdefault((float(r["m0_kg"]), float(r["rp1_m"])), []).append(float(r["speed_m_s"]))
worst, compared = 0.0, 0
for r in read(f"{out}/scipy_cold.csv"):
    key = (float(r["m0_kg"]), float(r["rp1_m"]))
    if r["speed_m_s"] and key in ours:
        s = float(r["speed_m_s"])
        worst = max(worst, min(abs(s - o) for o in ours[key]) / s)
        compared += 1
print(f"  agreement: {compared} pairs with a stable glide in both, largest speed difference {worst:.1e} relative")
EOF
