#!/usr/bin/env bash
# `glidelab track` against decoding the same video alone (through OpenCV's VideoCapture, to BGR, as
# OpenCV-based trackers read video; and through glidelab's own reader, to grey, as `glidelab track`
# reads it) and against a plain Python MOG2 tracker, whole process each, in one run, with each
# one's peak memory:
#   benches/track_vs_decode.sh VIDEO CAMERA.yaml [GLIDELAB]
# The commands take turns, 5 rounds, and each one's shortest time counts (on a shared machine the
# times move by 10 %). GLIDELAB defaults to target/debug/glidelab (what `make build` makes); the
# decode-only floor is examples/decode_only.rs, built in the same profile (`cargo build
# --examples`). The Python tracker needs opencv-python (pip install opencv-python-headless), which
# brings its own FFmpeg; NO_PYTHON=1 leaves it out. DECODE names another decode-only binary.
# Real H.264 footage at 1080p: benches/real_1080p.sh makes it from Tracktor's mouse video.
set -euo pipefail
cd "$(dirname "$0")/.."
video=$1
camera=$2
bin=${3:-target/debug/glidelab}
decode=${DECODE:-$(dirname "$bin")/examples/decode_only}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
python3 - "$video" "$camera" "$bin" "$decode" "$out" "${NO_PYTHON:-0}" <<'PY'
import os, subprocess, sys, time

video, camera, glidelab, decode, out, no_python = sys.argv[1:7]

def run(cmd):
    """Wall time (s) and peak resident memory (MB) of one whole process."""
    start = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - start
    if status != 0:
        sys.exit(f"{cmd[0]} failed: {p.stderr.read().decode()}")
    return wall, usage.ru_maxrss / 1024

commands = {
    "decode only": ([decode, video], 5),
    "decode grey only": ([decode, "--grey", video], 5),
    "glidelab track": ([glidelab, "-q", "track", video, "--calib", camera, "-o", f"{out}/track.csv"], 5),
}
if no_python != "1":
    commands["Python MOG2 tracker"] = (["python3", "benches/track_mog2.py", video, f"{out}/mog2.csv"], 3)
best = {k: (float("inf"), 0.0) for k in commands}
for r in range(5):
    for name, (cmd, rounds) in commands.items():
        if r < rounds:
            wall, mb = run(cmd)
            best[name] = (min(best[name][0], wall), max(best[name][1], mb))
frames = int(subprocess.run([decode, video], capture_output=True, text=True).stdout.split()[0])
d = best["decode only"][0]
print(f"{video}: {frames} frames, whole process, shortest of 5 runs (3 for Python), peak memory")
for name, (t, mb) in best.items():
    ratio = "" if name == "decode only" else f"  ({d / t:.2f}x OpenCV's decode-only speed)"
    print(f"  {name:20s} {t:7.2f} s  {frames / t:7.1f} frames/s  {mb:5.0f} MB{ratio}")
PY
