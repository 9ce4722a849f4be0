#!/usr/bin/env bash
# Instructions, L1/L3 misses and mispredicted branches per collision of edgas
# binaries on the engine command (BENCHMARKS.md), from cachegrind
# (load-independent):
#   edgas run scenarios/hcs-elastic.toml --json --quiet --set scene.particles=N \
#     --set scene.packing_fraction=0.1 --set run.samples=2 --set run.collisions_per_particle=C
# run at C = C1 and C = C2; per collision = (count(C2) - count(C1)) /
# (collisions(C2) - collisions(C1)), which removes set-up and lattice melting.
# D1 = the host's 32 KB 8-way L1d per core (lscpu sums both cores: 64 KiB) and
# LL = the host's 8 MB L3 (valgrind's default LL here is
# 64 MB); L2 is not simulated, prefetches are not modelled.
# Usage: tools/bench-engine-ir.sh N C1 C2 BINARY...
#   e.g. tools/bench-engine-ir.sh 32000 2.0 6.0 /tmp/edgas-old target/release/edgas
set -euo pipefail
cd "$(dirname "$0")/.."
n=$1; c1=$2; c2=$3; shift 3
echo "date: $(date -u +%FT%TZ); N = $n, C $c1 -> $c2; valgrind $(valgrind --version)"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for b in "$@"; do
  for c in "$c1" "$c2"; do
    valgrind --tool=cachegrind --cache-sim=yes --branch-sim=yes \
      --D1=32768,8,64 --LL=8388608,16,64 --cachegrind-out-file=/dev/null \
      "$b" run scenarios/hcs-elastic.toml --json --quiet \
      --set "scene.particles=$n" --set scene.packing_fraction=0.1 --set run.samples=2 \
      --set "run.collisions_per_particle=$c" --set "output.dir=\"$work/out-$c\"" \
      > "$work/s-$c.json" 2> "$work/cg-$c.txt"
  done
  python3 - "$b" "$work" "$c1" "$c2" <<'PY'
import json, re, sys
b, work, c1, c2 = sys.argv[1:]
def counts(c):
    text = open(f"{work}/cg-{c}.txt").read()
    get = lambda label: int(re.search(label + r":\s+([\d,]+)", text).group(1).replace(",", ""))
    s = json.load(open(f"{work}/s-{c}.json"))
    return s["collisions"], s["events"], [get("I +refs"), get("D1  misses"), get("LLd misses"), get("Mispredicts")]
n1, e1, k1 = counts(c1)
n2, e2, k2 = counts(c2)
d = n2 - n1
per = [(b2 - a2) / d for a2, b2 in zip(k1, k2)]
print(f"{b}: per collision Ir {per[0]:.1f}, D1 misses {per[1]:.2f}, LL data misses {per[2]:.2f}, "
      f"mispredicted branches {per[3]:.2f}; events per collision {(e2 - e1) / d:.3f}")
PY
done
