#!/usr/bin/env bash
# Every figure of BENCHMARKS.md's "Targets" table, measured in one sitting
# so that they belong together. Run it on a quiet machine (nothing else
# running) from a clean build of the commit to be measured:
#
#   tools/bench-targets.sh [OUT]      (default OUT: target/bench-targets)
#
# Prints a header (date, nproc, CPU, commit, load before and after) and one
# line per target: the figure, with medians where runs repeat. Raw outputs
# stay in OUT. About 10 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-target/bench-targets}"
rm -rf "$out" && mkdir -p "$out"
bin=target/release/edgas
cargo build --release --quiet
cargo bench --no-run --quiet --bench contact --bench geometric --bench dsmc --bench study 2>/dev/null
load() { cut -d' ' -f1-3 /proc/loadavg; }
echo "date: $(date -u +%F), nproc: $(nproc), cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), commit: $(git rev-parse --short HEAD), load: $(load)"
median() { python3 -c 'import sys, statistics; print(statistics.median(float(x) for x in sys.argv[1:]))' "$@"; }
json() { python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])' "$1" "$2"; }

# Contact solver: criterion's time for the 200-e grid at the default
# tolerances, over 200 collisions.
cargo bench --quiet --bench contact -- --output-format bencher \
  'collision/(dashpot|hertz)/dop853/e-grid-200/(1e-9|1e-10)$' 2>/dev/null >"$out/contact.txt" || true
python3 - "$out/contact.txt" <<'EOF'
import re, sys
for line in open(sys.argv[1]):
    m = re.match(r"test (\S+) \.\.\. bench:\s+([\d,]+) ns/iter", line)
    if m:
        print(f"contact solver {m.group(1)}: {int(m.group(2).replace(',', '')) / 200 / 1000:.2f} µs per collision")
EOF
EDGAS_BENCH_ERRORS=dashpot:dop853:1e-9 cargo bench --quiet --bench contact 2>&1 | grep '^| 1e-9' | sed 's/^/contact error dashpot: /' || true
EDGAS_BENCH_ERRORS=hertz:dop853:1e-10 cargo bench --quiet --bench contact 2>&1 | grep '^| 1e-10' | sed 's/^/contact error hertz: /' || true

# Rule tables: build, check (max error, lookup), whole-process load.
dashpot=(--model linear-dashpot --stiffness 1.5e5 --damping 1000 --radius 0.1 --density 1140 --speeds 0.01:10)
rubber=(--model viscoelastic --material soft-silicon-rubber --dissipation 1e-4 --radius 0.1 --speeds 0.05:50)
for name in dashpot rubber; do
  declare -n args=$name
  /usr/bin/time -f '%e %U' -o "$out/$name-build.time" "$bin" table build "${args[@]}" -o "$out/$name.json" --json >"$out/$name-build.json"
  "$bin" table check "$out/$name.json" --json >"$out/$name-check.json"
  loads=()
  for _ in 1 2 3 4 5; do
    s=$(date +%s%N); "$bin" table show "$out/$name.json" >/dev/null; e=$(date +%s%N)
    loads+=("$(( (e - s) / 1000000 ))")
  done
  echo "table $name: entries $(json "$out/$name-check.json" entries), check max error $(json "$out/$name-check.json" max_error), lookup $(json "$out/$name-check.json" lookup_ns) ns, build wall/user $(cat "$out/$name-build.time") s, table show $(median "${loads[@]}") ms (median of 5)"
done

# Engine throughput and memory (constant rule, elastic gas, lattice start).
tools/bench-engine-ab.sh 5 32000 20 "$bin" >"$out/engine-32000.txt"
tools/bench-engine-ab.sh 3 1000000 2.0 "$bin" >"$out/engine-1e6.txt"
for f in engine-32000 engine-1e6; do
  echo "$f: $(tail -n 1 "$out/$f.txt"); bytes/particle $(awk '$1 !~ /:$/ && $5 ~ /^[0-9.]+$/ {print $5; exit}' "$out/$f.txt")"
done

# Geometric against constant rule (criterion medians, ms per 20 000 collisions).
cargo bench --quiet --bench geometric -- --output-format bencher 2>/dev/null >"$out/geometric.txt" || true
python3 - "$out/geometric.txt" <<'EOF'
import re, sys
t = {}
for line in open(sys.argv[1]):
    m = re.match(r"test rule_cost/(\w+)/N=\d+/phi=([\d.e-]+) \.\.\. bench:\s+([\d,]+) ns/iter", line)
    if m:
        t.setdefault(m.group(2), {})[m.group(1)] = int(m.group(3).replace(',', '')) / 1e6
for phi, r in sorted(t.items(), key=lambda kv: float(kv[0])):
    if {"constant", "geometric"} <= r.keys():
        print(f"geometric/constant at phi = {phi}: {r['constant']:.1f} / {r['geometric']:.1f} ms = {r['geometric'] / r['constant']:.3f}x")
EOF

# DSMC, one core.
rates=()
for _ in 1 2 3 4 5; do
  "$bin" run scenarios/hcs-cooling.toml --json --quiet --set 'scene.kind="dsmc"' \
    --set scene.particles=100000 --set run.collisions_per_particle=20.0 \
    --set "output.dir=\"$out/dsmc\"" >"$out/dsmc.json"
  rates+=("$(json "$out/dsmc.json" collisions_per_second)")
done
echo "dsmc constant: $(median "${rates[@]}") collisions/s (median of 5)"

# MCAP log overhead at the default 100 frames.
tools/mcap-overhead.sh 9 "$bin" >"$out/mcap.txt"
echo "mcap: $(grep '^median wall' "$out/mcap.txt")"

# The main study, --jobs 1 and 2 alternating.
EDGAS_BENCH_REPEATS=3 cargo bench --quiet --bench study 2>&1 | tee "$out/study.txt" | grep -i 'median\|speed-up' || true

echo "load after: $(load)"
