#!/usr/bin/env bash
# The web page in headless Chromium: builds it (scripts/build-web.sh),
# serves web/dist on localhost, and runs web/test/page.test.mjs
# (playwright-core driving Debian's chromium): the demo's image hashes to
# `phong demo`'s PNG, drag, toggle, click, download, picked, dropped and bad
# files. With --bench, also ms per frame in the browser for the demo and the
# bunny at 1280×720 against native phong with one thread, in alternated
# rounds (PHONG_BENCH_ROUNDS, 5), with the median of the per-round ratios
# (web/test/bench.mjs).
# Needs: Debian's chromium, Node.js and npm, python3 (the file server).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
bench="${1:-}"
scripts/build-web.sh > /dev/null
cargo build --release --locked -p phong-cli > /dev/null 2>&1
(cd web/test && npm ci --no-audit --no-fund --silent)
tmp="$(mktemp -d)"
port=$((20000 + RANDOM % 20000))
python3 web/test/serve.py web/dist "$port" > "$tmp/http.log" 2>&1 &
server=$!
trap 'kill $server 2> /dev/null || true; rm -rf "$tmp"' EXIT
target/release/phong demo --width 640 --height 360 -o "$tmp/demo.png"
printf 'v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\nf 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 4 8 7\nf 4 7 3\nf 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6\n' > "$tmp/cube.obj"
printf 'v 0 0 0\nf 1 2 3\n' > "$tmp/broken.obj"
truncate -s 2G "$tmp/huge.obj"
for _ in $(seq 50); do python3 -c "import urllib.request; urllib.request.urlopen(\"http://127.0.0.1:$port/\")" 2> /dev/null && break; sleep 0.1; done
PHONG_URL="http://127.0.0.1:$port" PHONG_SHA256="$(sha256sum "$tmp/demo.png" | cut -d' ' -f1)" PHONG_FILES="$tmp" \
    PHONG_BIN="$here/target/release/phong" node web/test/page.test.mjs
if [ -n "$bench" ]; then
    # the page's frames (the View's, its geometry kept while nothing moves)
    # against native --interaction material, one thread, in alternated
    # rounds: the ratio per round, as this machine's speed drifts
    PHONG_BUNNY="${SHARED:-$here/../shared}/assets/StanfordBunny/StanfordBunny.toml" \
        node web/test/bench.mjs "${PHONG_BENCH_ROUNDS:-5}" --native "$here/target/release/phong" "http://127.0.0.1:$port"
fi
