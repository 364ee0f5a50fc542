#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for the sweep tests and for trying
# `metarl sweep --backend slurm` without a cluster: munged, slurmctld and slurmd from
# Debian's slurm-wlm, with their config and state in one directory.
#   scripts/slurm_local.sh start DIR   # writes DIR/slurm.conf, starts the daemons, waits until the node is idle
#   scripts/slurm_local.sh stop DIR    # stops the daemons it started
# Clients find the cluster through SLURM_CONF=DIR/slurm.conf. Needs root (slurmd runs jobs
# as their submitting user); scripts/install.sh installs the packages.
set -euo pipefail
cmd=${1:?usage: scripts/slurm_local.sh start|stop DIR}
dir=$(mkdir -p "${2:?usage: scripts/slurm_local.sh start|stop DIR}" && cd "$2" && pwd)

stop() {
  for name in slurmd slurmctld munged; do
    if [ -f "$dir/$name.pid" ]; then
      pid=$(cat "$dir/$name.pid")
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
      rm -f "$dir/$name.pid"
    fi
  done
}

if [ "$cmd" = stop ]; then stop; exit 0; fi
[ "$cmd" = start ] || { echo "usage: scripts/slurm_local.sh start|stop DIR" >&2; exit 2; }
for tool in munged slurmctld slurmd sinfo; do
  command -v "$tool" >/dev/null || { echo "slurm_local.sh: $tool not found (scripts/install.sh installs slurm-wlm)" >&2; exit 1; }
done
[ "$(id -u)" -eq 0 ] || { echo "slurm_local.sh: needs root (slurmd, munged)" >&2; exit 1; }

host=$(hostname -s)
node=$(slurmd -C | head -n 1)  # NodeName=... CPUs=... RealMemory=... as slurmd sees this machine
mkdir -p "$dir/state" "$dir/spool" "$dir/munge" "$dir/log"
chown munge:munge "$dir/munge" 2>/dev/null || true
[ -f /etc/munge/munge.key ] || { echo "slurm_local.sh: /etc/munge/munge.key missing (reinstall munge)" >&2; exit 1; }
cat >"$dir/slurm.conf" <<CONF
ClusterName=metarl-local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldPort=6917
SlurmdPort=6918
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
KillWait=30
$node State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

stop  # a cluster left over from an earlier start
munged --force --socket="$dir/munge/munge.socket" --pid-file="$dir/munged.pid" \
  --log-file="$dir/log/munged.log" --seed-file="$dir/munge/seed" 2>>"$dir/log/munged.log"
# The daemons and clients all look for munge's socket where Slurm's auth plugin is told to.
sed -i "s|^AuthType=auth/munge|AuthType=auth/munge\nAuthInfo=socket=$dir/munge/munge.socket|" "$dir/slurm.conf"
export SLURM_CONF="$dir/slurm.conf"
slurmctld -f "$dir/slurm.conf"
slurmd -f "$dir/slurm.conf"
for _ in $(seq 1 100); do
  state=$(sinfo -h -N -o '%t' 2>/dev/null | head -n 1 || true)
  if [ "$state" = idle ] || [ "$state" = mix ]; then
    echo "slurm_local.sh: cluster up (node $host $state); export SLURM_CONF=$dir/slurm.conf"
    exit 0
  fi
  sleep 0.2
done
echo "slurm_local.sh: the node did not come up (state '${state:-none}'); logs in $dir/log" >&2
tail -n 20 "$dir/log/"*.log >&2 || true
exit 1
