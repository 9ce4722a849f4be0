#!/usr/bin/env bash
# Large-N engine benchmark: collisions per second (event loop only) and engine
# bytes per particle of an elastic gas, N = 1e4, 1e5, 1e6 at φ = 0.1 and 0.3,
# through `edgas run` (lattice start, C = 10 collisions per particle, two
# samples). Prints one Markdown table row per case, plus the machine header.
# Usage: tools/bench-engine-large.sh [N ...]   (default: 10000 100000 1000000)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
sizes=("${@:-10000 100000 1000000}")
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "date: $(date -u +%FT%TZ); commit: $(git rev-parse --short HEAD); nproc: $(nproc); cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); load: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "| N | φ | collisions | collisions/s (loop) | bytes/particle | wall s |"
echo "|---|---|---|---|---|---|"
for n in ${sizes[*]}; do
  for phi in 0.1 0.3; do
    json=$(./target/release/edgas run scenarios/hcs-elastic.toml --json --quiet \
      --set "scene.particles=$n" --set "scene.packing_fraction=$phi" \
      --set run.collisions_per_particle=10.0 --set run.samples=2 \
      --set "output.dir=\"$out/$n-$phi\"")
    echo "$json" | python3 -c '
import json, sys
s = json.load(sys.stdin)
n, phi = sys.argv[1], sys.argv[2]
row = (n, phi, s["collisions"], "%.3e" % s["collisions_per_second"], "%.1f" % s["bytes_per_particle"], "%.1f" % s["wall_seconds"])
print("| " + " | ".join(str(x) for x in row) + " |")
' "$n" "$phi"
  done
done
