#!/usr/bin/env bash
# Instructions per collision of the event loop (valgrind, load-independent)
# for the geometric rule against the constant rule in the same scene:
# N = 10 000 spheres (radius 0.1 m, 1140 kg/m³, T = 60 J), elastic linear
# dashpot k = 7e7 N/m (m = 4.78 kg, τ = π √(m/(2k)) ≈ 5.8e-4 s, ν τ ≈ 0.02 at φ = 0.1), geometric rule
# (max_error 1e-6) against constant ε = 1; lattice start, seed 7.
# Ir per collision = (Ir(C = 8) − Ir(C = 2)) / (collisions(8) − collisions(2)),
# which removes set-up, table loading and the first melting collisions.
# Usage: tools/bench-geometric-ir.sh [BINARY] [φ ...]   (default: target/release/edgas, 0.01 0.1 0.3)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/edgas}
shift || true
phis=("${@:-0.01 0.1 0.3}")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export EDGAS_CACHE="$work/cache"
echo "date: $(date -u +%FT%TZ); commit: $(git rev-parse --short HEAD); binary: $bin"
echo "| φ | rule | Ir per collision | events per collision |"
echo "|---|---|---|---|"
for phi in ${phis[*]}; do
  for rule in constant geometric; do
    if [ "$rule" = geometric ]; then spec='kind = "geometric"
max_error = 1e-6'; else spec='kind = "constant"
restitution = 1.0'; fi
    cat > "$work/s.toml" <<TOML
version = 1
[scene]
kind = "event-driven"
particles = 10000
packing_fraction = $phi
seed = 7
[material]
model = "linear-dashpot"
stiffness = 7e7
damping = 0.0
[species]
radius = 0.1
density = 1140.0
[initial]
temperature = 60.0
[rule]
$spec
[run]
collisions_per_particle = 2.0
samples = 2
[output]
dir = "$work/out"
TOML
    "$bin" run "$work/s.toml" --quiet >/dev/null # builds the table cache outside the count
    declare -A ir col ev
    for c in 2 8; do
      json=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" run "$work/s.toml" --json --quiet \
        --set run.collisions_per_particle=$c.0 2>"$work/vg")
      ir[$c]=$(grep -o 'Collected : [0-9]*' "$work/vg" | awk '{print $3}')
      col[$c]=$(echo "$json" | python3 -c 'import json,sys; print(json.load(sys.stdin)["collisions"])')
      ev[$c]=$(echo "$json" | python3 -c 'import json,sys; print(json.load(sys.stdin)["events"])')
    done
    python3 -c "
c = ${col[8]} - ${col[2]}
print('| $phi | $rule | %.0f | %.2f |' % ((${ir[8]} - ${ir[2]}) / c, (${ev[8]} - ${ev[2]}) / c))"
  done
done
