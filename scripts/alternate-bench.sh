#!/usr/bin/env bash
# Two or more phong binaries on one scene, alternated round by round (this
# machine's frame times jump 10–40 % between runs): per binary, the median
# over ROUNDS of `phong bench`'s median and min, and each against the first.
#   scripts/alternate-bench.sh ROUNDS THREADS SCENE.toml OLD/phong NEW/phong [...]
set -euo pipefail
rounds="$1"; threads="$2"; scene="$3"; shift 3
for _ in $(seq "$rounds"); do
    for b in "$@"; do
        "$b" bench "$scene" --frames 15 --threads "$threads" --width 1920 --height 1080 |
            sed -n "s|.*median=\([0-9.]*\) min=\([0-9.]*\).*|$b \1 \2|p"
    done
done | python3 -c '
import sys, statistics, collections
med, mn = collections.defaultdict(list), collections.defaultdict(list)
for line in sys.stdin:
    b, m, n = line.split()
    med[b].append(float(m)); mn[b].append(float(n))
base = None
for b in med:
    m, n = statistics.median(med[b]), statistics.median(mn[b])
    base = base or (m, n)
    print(f"{b}: median {m:.3f} ms ({(m / base[0] - 1) * 100:+.1f} %), min {n:.3f} ms ({(n / base[1] - 1) * 100:+.1f} %)")
'
