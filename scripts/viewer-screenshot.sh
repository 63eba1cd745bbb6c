#!/usr/bin/env bash
# Starts the real viewer window under Xvfb, as a user would: waits for the
# window titled "phong", drags to turn the model, clicks a pixel of the image
# (the explanation panel and the n, l, r, v arrows), takes a screenshot,
# and quits with Ctrl+Q, checking the exit status is 0. Needs Debian's xvfb,
# xdotool and imagemagick, and a release build of phong-view:
#   cargo build --release -p phong-view && scripts/viewer-screenshot.sh [SCENE|MESH] [OUT.png] [VIEWER FLAGS...]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
input="${1:-}"
out="${2:-$here/docs/viewer.png}"
shift $(( $# > 2 ? 2 : $# ))
display=":$((90 + RANDOM % 9))"
Xvfb "$display" -screen 0 1400x800x24 -nolisten tcp > /dev/null 2>&1 &
xvfb=$!
trap 'kill $xvfb 2> /dev/null || true' EXIT
export DISPLAY="$display"
export LIBGL_ALWAYS_SOFTWARE=1
sleep 1
start=$(date +%s.%N)
"$here/target/release/phong-view" ${input:+"$input"} "$@" &
viewer=$!
window=""
for _ in $(seq 100); do
    window=$(xdotool search --name '^phong' 2> /dev/null | head -1 || true)
    [ -n "$window" ] && break
    sleep 0.1
done
[ -n "$window" ] || { echo "viewer-screenshot: no window titled phong"; exit 1; }
echo "viewer-screenshot: window after $(echo "$(date +%s.%N) - $start" | bc) s"
sleep 2
xdotool windowmove "$window" 0 0 windowsize "$window" 1400 800
sleep 1
# drag across the image (the central panel), then click its centre
xdotool mousemove 620 380 mousedown 1 mousemove 660 370 mousemove 700 360 mouseup 1
sleep 1
xdotool mousemove 640 400 click 1
sleep 3
import -window root "$out"
echo "viewer-screenshot: $out"
xdotool mousemove 640 400 windowfocus "$window" key ctrl+q
for _ in $(seq 50); do
    kill -0 "$viewer" 2> /dev/null || break
    sleep 0.1
done
if kill -0 "$viewer" 2> /dev/null; then
    echo "viewer-screenshot: Ctrl+Q did not close the window"
    kill "$viewer"
    exit 1
fi
wait "$viewer"
echo "viewer-screenshot: exit status $?"
