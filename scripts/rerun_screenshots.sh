#!/usr/bin/env bash
# Screenshots of Rerun recordings as the README shows them, on a machine without a GPU or a display:
# the Rerun viewer (rerun-sdk's) under Xvfb, drawn by Mesa's software renderer.
#   scripts/rerun_screenshots.sh RECORDING TIME_S OUT.png [EYE_X EYE_Y EYE_Z]
# The recording is cut at TIME_S and framed by scripts/rerun_view.py (the camera at EYE from the base,
# in its heading frame). Needs the packages xvfb and xdotool, and target/pyvenv with rerun-sdk
# (scripts/test.sh installs it).
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -ge 3 ] || { sed -n 2,7p "$0"; exit 2; }
recording=$1 at_s=$2 out=$3
eye=("${4:--1.8}" "${5:-2.4}" "${6:-1.3}")
py=target/pyvenv/bin/python
work=$(mktemp -d)
trap 'rm -rf "$work"; [ -n "${xvfb:-}" ] && kill "$xvfb" 2>/dev/null || true' EXIT
"$py" scripts/rerun_view.py shot "$recording" "$at_s" "$work/shot" --eye "${eye[@]}"
export DISPLAY=:97
Xvfb "$DISPLAY" -screen 0 1600x1000x24 >/dev/null 2>&1 &
xvfb=$!
sleep 1
# The pointer rests on the top bar, where hovering shows nothing.
(for _ in $(seq 50); do xdotool mousemove 640 10 2>/dev/null || true; sleep 0.1; done) &
# The viewer exits with its own code after a screenshot; the file is what counts.
target/pyvenv/bin/rerun --window-size 1280x800 --screenshot-to "$out" "$work/shot.rrd" "$work/shot.rbl" \
  >"$work/viewer.log" 2>&1 || true
[ -s "$out" ] || { cat "$work/viewer.log"; exit 1; }
echo "$out"
