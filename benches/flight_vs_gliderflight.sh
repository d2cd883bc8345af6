#!/usr/bin/env bash
# `glidelab flight` beside gliderflight 1.2.0 on the Slocum comet (tests/data/slocum-comet), with
# gliderflight's example settings, in one run: benches/flight_vs_gliderflight.sh [--dynamic]
# [GLIDELAB]. Prints each fit's wall time and values: the steady fit of Cd0 and mg, the combined
# fit with the lift on the depth rate and the ADCP speed (gliderflight with its default tolerances
# and run to convergence; glidelab with gliderflight's equal weights), and with --dynamic the
# dynamic fits (gliderflight's takes about 400 s on 2 cores). glidelab's times are whole processes
# (reading, fitting, the jackknife, writing); gliderflight's are its fit alone. Needs python3 with
# gliderflight, numpy and scipy (pip install gliderflight==1.2.0 numpy scipy); GLIDELAB defaults
# to target/debug/glidelab (what `make build` makes).
set -euo pipefail
cd "$(dirname "$0")/.."
dynamic=""
if [ "${1:-}" = "--dynamic" ]; then dynamic="--dynamic"; shift; fi
bin=${1:-target/debug/glidelab}
data=tests/data/slocum-comet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
common=(--glider datasets/flight/slocum-comet.toml --min-depth 10dbar --max-depth 35dbar --above-bottom 0)

glidelab() { # name, then flight's options; prints name, seconds and the fitted values
  local name=$1
  shift
  local s e
  s=$(date +%s.%N)
  "$bin" -q --json flight "$data" "${common[@]}" "$@" -o "$out/$name" >"$out/$name.json"
  e=$(date +%s.%N)
  python3 - "$name" "$(python3 -c "print($e - $s)")" "$out/$name.json" <<'PY'
import json, sys
name, seconds, path = sys.argv[1], float(sys.argv[2]), sys.argv[3]
r = json.load(open(path))
values = " ".join(f"{p['name']} {p['value']:.7g}" for p in r["parameters"] if p["fitted"])
print(f"glidelab {name}\t{seconds:.2f}\t{values}\tspeed RMS {r['fit']['speed_rms_m_s']:.4f}")
PY
}

glidelab steady
glidelab combined --fit cd0,mass,cl_alpha --speed yes --weights equal
[ -n "$dynamic" ] && glidelab dynamic --model dynamic
python3 benches/flight_gliderflight.py "$data/gliderflight_data.npy" $dynamic
