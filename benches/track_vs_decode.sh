#!/usr/bin/env bash
# `glidelab track` against decoding the same video alone and against a plain Python MOG2 tracker,
# whole process each, in one run: benches/track_vs_decode.sh VIDEO CAMERA.yaml [GLIDELAB]
# The commands take turns, 5 rounds, and each one's shortest time counts (on a shared machine the
# times move by 10 %). GLIDELAB defaults to
# target/debug/glidelab (what `make build` makes); the decode-only floor is examples/decode_only.rs,
# built in the same profile (`cargo build --examples`). The Python tracker needs opencv-python
# (pip install opencv-python-headless), which brings its own FFmpeg. DECODE names another
# decode-only binary.
set -euo pipefail
cd "$(dirname "$0")/.."
video=$1
camera=$2
bin=${3:-target/debug/glidelab}
decode=${DECODE:-$(dirname "$bin")/examples/decode_only}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

now() { date +%s.%N; }
frames=$("$decode" "$video" | cut -d' ' -f1)
d="float('inf')"; t=$d; m=$d
for _ in 1 2 3 4 5; do
  s=$(now); "$decode" "$video" >/dev/null; e=$(now); d=$(python3 -c "print(min($d, $e - $s))")
  s=$(now); "$bin" -q track "$video" --calib "$camera" -o "$out/track.csv" >/dev/null; e=$(now); t=$(python3 -c "print(min($t, $e - $s))")
done
for _ in 1 2 3; do
  s=$(now); python3 benches/track_mog2.py "$video" "$out/mog2.csv" >/dev/null; e=$(now); m=$(python3 -c "print(min($m, $e - $s))")
done
python3 - "$frames" "$d" "$t" "$m" <<PY
import sys
n, d, t, m = int(sys.argv[1]), *map(float, sys.argv[2:5])
print(f"$video: {n} frames, whole process, shortest of 5 runs (3 for Python)")
print(f"  decode only         {d:7.2f} s  {n / d:6.1f} frames/s")
print(f"  glidelab track      {t:7.2f} s  {n / t:6.1f} frames/s  ({d / t:.2f}x decode-only speed)")
print(f"  Python MOG2 tracker {m:7.2f} s  {n / m:6.1f} frames/s  ({d / m:.2f}x decode-only speed)")
PY
