#!/usr/bin/env bash
# Real footage at 1080p H.264 for benches/track_vs_decode.sh: Tracktor's mouse video (a real
# camera's 640 x 480 H.264, tests/data/tracktor-mouse, MIT licence), its first 3000 frames
# scaled to 1920 x 1080 and encoded with libx264 (preset veryfast, CRF 18, a keyframe every 250
# frames: FFmpeg's defaults), and a camera file of that size; then both videos benchmarked.
#   benches/real_1080p.sh [OUT_DIR] [GLIDELAB]
# Needs the ffmpeg command (Debian's package ffmpeg, installed with apt-get when missing).
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-target/real-1080p}
bin=${2:-target/debug/glidelab}
mouse=${MOUSE:-tests/data/tracktor-mouse/mouse_video.mp4}
mkdir -p "$dir"
if ! command -v ffmpeg >/dev/null; then
  sudo=""; [ "$(id -u)" = 0 ] || sudo=sudo
  $sudo apt-get update -qq && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends ffmpeg >/dev/null
fi
if [ ! -f "$dir/mouse_1080p.mp4" ]; then
  ffmpeg -v error -y -i "$mouse" -frames:v 3000 -vf scale=1920:1080 -c:v libx264 -preset veryfast -crf 18 \
    -pix_fmt yuv420p "$dir/tmp.mp4"
  mv "$dir/tmp.mp4" "$dir/mouse_1080p.mp4"
fi
# The mouse video's camera file (no distortion) at the new size: focal lengths and centre scaled.
sed -e 's/image_width: 640/image_width: 1920/; s/image_height: 480/image_height: 1080/' \
  -e 's/data: \[ 500., 0., 320., 0., 500., 240., 0., 0., 1. \]/data: [ 1500., 0., 960., 0., 1125., 540., 0., 0., 1. ]/' \
  tests/data/tracktor-mouse/camera.yaml > "$dir/camera.yaml"
grep -q "1500" "$dir/camera.yaml" || { echo "real_1080p.sh: the mouse camera file is not the expected one" >&2; exit 1; }
benches/track_vs_decode.sh "$dir/mouse_1080p.mp4" "$dir/camera.yaml" "$bin"
benches/track_vs_decode.sh "$mouse" tests/data/tracktor-mouse/camera.yaml "$bin"
