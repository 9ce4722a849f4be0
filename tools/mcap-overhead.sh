#!/usr/bin/env bash
# Cost of the MCAP log in `edgas run` (BENCHMARKS.md, "MCAP logs"): alternating pairs
# of the shipped hcs-cooling run (32 000 spheres, C = 50) without and with
# the log at the default 100 frames. Prints per pair: wall, user and sys
# seconds without | with, and the load average; then the medians.
#
#   tools/mcap-overhead.sh [PAIRS] [BIN]     (defaults: 5, target/release/edgas)
#
# Run from the repository root after `cargo build --release`. Outputs go to
# /tmp/mcap-overhead/{a,b}.
set -eu
pairs=${1:-5}
bin=${2:-target/release/edgas}
out=/tmp/mcap-overhead
mkdir -p "$out"
TIMEFORMAT="%R %U %S"
rows=()
for _ in $(seq "$pairs"); do
  a=$( { time "$bin" run scenarios/hcs-cooling.toml --quiet --set "output.dir=\"$out/a\"" >/dev/null; } 2>&1 )
  b=$( { time "$bin" run scenarios/hcs-cooling.toml --quiet --set "output.dir=\"$out/b\"" --set 'output.mcap="run.mcap"' >/dev/null; } 2>&1 )
  load=$(cut -d' ' -f1-3 /proc/loadavg)
  echo "without: $a | with: $b | load $load"
  rows+=("$a $b")
done
printf '%s\n' "${rows[@]}" | python3 -c '
import sys, statistics as st
r = [list(map(float, l.split())) for l in sys.stdin if l.strip()]
m = [st.median(c) for c in zip(*r)]
print(f"median wall {m[0]:.3f} s without, {m[3]:.3f} s with: {100 * (m[3] / m[0] - 1):+.1f}%")
print(f"median user+sys {st.median(x[1] + x[2] for x in r):.3f} s without, {st.median(x[4] + x[5] for x in r):.3f} s with")
ratios = sorted(x[3] / x[0] for x in r)
print("wall ratio per pair:", " ".join(f"{q:.3f}" for q in ratios), f"(median {st.median(ratios):.3f})")
'
ls -l "$out/b/run.mcap"
