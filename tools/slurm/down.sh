#!/usr/bin/env bash
# Stop the single-node cluster of tools/slurm/up.sh [DIR] and remove DIR.
# Jobs first: job processes and slurmstepd outlive the daemons, and
# slurmstepd ignores SIGTERM, so every job is cancelled and squeue must be
# empty before the daemons (and only the ones up.sh started, by pid) stop.
set -uo pipefail

dir="${1:-${TMPDIR:-/tmp}/edgas-slurm}"
if [ ! -e "$dir/pids" ]; then
  echo "slurm/down.sh: no $dir/pids: no cluster from this folder is up" >&2
  exit 0
fi
export SLURM_CONF="$dir/slurm.conf"

# %F: the array's job id for array tasks (scancel refuses an element's own id)
jobs="$(squeue -h -o %F 2>/dev/null | sort -u)"
if [ -n "$jobs" ]; then
  # shellcheck disable=SC2086
  scancel $jobs
  for _ in $(seq 300); do
    [ -z "$(squeue -h -o %A 2>/dev/null)" ] && break
    sleep 0.1
  done
fi
left="$(squeue -h -o %A 2>/dev/null)"
[ -z "$left" ] || echo "slurm/down.sh: jobs still listed after 30 s: $left" >&2

# The daemons in the reverse order of their start.
tac "$dir/pids" | while read -r name pid; do
  kill "$pid" 2>/dev/null || continue
  for _ in $(seq 100); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  if kill -0 "$pid" 2>/dev/null; then
    echo "slurm/down.sh: $name ($pid) did not stop on SIGTERM in 10 s: SIGKILL" >&2
    kill -9 "$pid" 2>/dev/null
  fi
done
rm -rf "$dir"
echo "slurm/down.sh: cluster down"
