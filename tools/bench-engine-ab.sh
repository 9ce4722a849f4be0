#!/usr/bin/env bash
# Interleaved A/B of edgas binaries on the engine command (BENCHMARKS.md):
#   edgas run scenarios/hcs-elastic.toml --json --quiet --set scene.particles=N \
#     --set scene.packing_fraction=0.1 --set run.samples=2 --set run.collisions_per_particle=C
# Runs every binary once per round, in turn, for ROUNDS rounds, and prints one
# line per run: binary, loop collisions_per_second, collisions, events,
# bytes_per_particle, user CPU s, max RSS KB, 1-minute load; then the median
# collisions_per_second of each binary. Copy the old binary to /tmp first.
# Usage: tools/bench-engine-ab.sh ROUNDS N C BINARY...
#   e.g. tools/bench-engine-ab.sh 3 1000000 2.0 /tmp/edgas-old target/release/edgas
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=$1; n=$2; c=$3; shift 3
echo "date: $(date -u +%FT%TZ); nproc: $(nproc); cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); N = $n, C = $c"
results=$(mktemp)
trap 'rm -f "$results"' EXIT
for _ in $(seq "$rounds"); do
  for b in "$@"; do
    out=$(mktemp -d)
    usage=$( { /usr/bin/time -f '%U %M' "$b" run scenarios/hcs-elastic.toml --json --quiet \
      --set "scene.particles=$n" --set scene.packing_fraction=0.1 --set run.samples=2 \
      --set "run.collisions_per_particle=$c" --set "output.dir=\"$out\"" > "$out/s.json"; } 2>&1 )
    python3 -c '
import json, sys
s = json.load(open(sys.argv[1]))
print(sys.argv[2], "%.4e" % s["collisions_per_second"], s["collisions"], s["events"],
      "%.1f" % s["bytes_per_particle"], sys.argv[3], sys.argv[4])
' "$out/s.json" "$b" "$usage" "$(cut -d' ' -f1 /proc/loadavg)" | tee -a "$results"
    rm -rf "$out"
  done
done
python3 -c '
import statistics, sys
rates = {}
for line in open(sys.argv[1]):
    f = line.split()
    rates.setdefault(f[0], []).append(float(f[1]))
for b, r in rates.items():
    print("median", b, "%.3e" % statistics.median(r), "over", len(r), "runs")
' "$results"
