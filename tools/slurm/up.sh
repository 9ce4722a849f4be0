#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for trying `edgas study
# --slurm` and for CI (docs/slurm.md, "A cluster on one machine").
#
#   sudo tools/slurm/up.sh [DIR]     # then: export SLURM_CONF=DIR/slurm.conf
#   sudo tools/slurm/down.sh [DIR]
#
# Needs root and Debian's packages slurmctld, slurmd, slurm-client and
# munge (installed here with apt-get when missing). Runs without systemd
# and without cgroups: munged as user munge, slurmctld and slurmd as root in
# the foreground (`-D`) in the background of this shell, their pids in
# DIR/pids. Everything Slurm writes (config, state, spool, logs) is under
# DIR (default ${TMPDIR:-/tmp}/edgas-slurm), so nothing in /etc changes and
# every client command needs SLURM_CONF=DIR/slurm.conf.
set -euo pipefail

dir="${1:-${TMPDIR:-/tmp}/edgas-slurm}"
if [ "$(id -u)" -ne 0 ]; then
  echo "slurm/up.sh: needs root (the daemons run as root; try sudo)" >&2
  exit 2
fi
if [ -e "$dir/pids" ]; then
  echo "slurm/up.sh: $dir/pids exists: a cluster from this folder is up; run tools/slurm/down.sh $dir first" >&2
  exit 2
fi

for daemon in slurmctld slurmd; do
  if pid="$(pgrep -x "$daemon")"; then
    echo "slurm/up.sh: a $daemon is already running (pid $pid); this cluster's daemons use Slurm's default ports 6817 and 6818, so stop it first" >&2
    exit 2
  fi
done

need=()
for cmd in slurmctld slurmd sbatch munged; do
  command -v "$cmd" >/dev/null || need+=("$cmd")
done
if [ "${#need[@]}" -gt 0 ]; then
  echo "slurm/up.sh: installing slurmctld slurmd slurm-client munge (missing: ${need[*]})"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -q --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null ||
    { apt-get update -q >/dev/null && apt-get install -y -q --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null; }
fi

mkdir -p "$dir"/{state,spool,log}
dir="$(cd "$dir" && pwd)"
: >"$dir/pids"

# munge: reuse one that answers; else start our own (the package makes the
# key but not /run/munge, and munged refuses to run as root).
if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  echo "slurm/up.sh: reusing the munged that answers"
else
  mkdir -p /run/munge && chown munge:munge /run/munge
  runuser -u munge -- /usr/sbin/munged
  for _ in $(seq 50); do
    [ -s /run/munge/munged.pid ] && munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break
    sleep 0.1
  done
  echo "munged $(cat /run/munge/munged.pid)" >>"$dir/pids"
fi

host="$(hostname -s)"
node="$(slurmd -C | head -n 1)"   # NodeName=<host> CPUs=... RealMemory=...
cat >"$dir/slurm.conf" <<CONF
# Written by tools/slurm/up.sh: one node, no cgroups, no accounting.
ClusterName=edgas
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
# No cgroups needed:
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
# Start array tasks at once, not in waves 3 s apart:
SchedulerParameters=batch_sched_delay=0
# A merge whose array failed is cancelled instead of pending for ever:
DependencyParameters=kill_invalid_depend
# scontrol still shows finished jobs for an hour (there is no sacct):
MinJobAge=3600
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
MailProg=/bin/true
ReturnToService=2
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$dir/slurm.conf"

slurmctld -D -c >>"$dir/log/slurmctld.out" 2>&1 &
echo "slurmctld $!" >>"$dir/pids"
slurmd -D >>"$dir/log/slurmd.out" 2>&1 &
echo "slurmd $!" >>"$dir/pids"

# Up when the node is idle.
for _ in $(seq 300); do
  state="$(sinfo -h -N -o %T 2>/dev/null | head -n 1 || true)"
  [ "$state" = "idle" ] && break
  sleep 0.1
done
if [ "$state" != "idle" ]; then
  echo "slurm/up.sh: the node is not idle after 30 s (state: '${state:-none}'); logs in $dir/log" >&2
  tail -n 20 "$dir"/log/* >&2 || true
  exit 1
fi
echo "slurm/up.sh: cluster up (node $host idle)"
echo "export SLURM_CONF=$dir/slurm.conf"
