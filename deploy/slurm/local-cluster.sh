#!/usr/bin/env bash
# A single-node Slurm on this machine (munge, slurmctld, slurmd), for tests
# and for trying the farm's Slurm launcher and batch scripts. As root.
#
#   deploy/slurm/local-cluster.sh up      # start; prints the SLURM_CONF to export
#   deploy/slurm/local-cluster.sh down    # stop everything it started, remove its state
#   deploy/slurm/local-cluster.sh status
#
# Everything lives under $VOLFARM_SLURM_DIR (default /tmp/volfarm-slurm): its
# own munge key and socket, slurm.conf, state, spool and logs; nothing under
# /etc is touched, so a real Slurm on the machine is left alone. Clients find
# it through SLURM_CONF=$VOLFARM_SLURM_DIR/slurm.conf.
#
# The settings are the ones measured to work on these Debian 12 machines
# (shared/STACK.md): proctrack/linuxproc and task/none (the cgroup plugins fail
# in containers), MpiDefault=pmix (srun --mpi=pmix; Debian's OpenMPI has no
# PMI-2 client), SlurmUser=root, munge's key owned by root with mode 0400,
# batch_sched_delay=0 (no 3 s start grid).
set -euo pipefail

DIR=${VOLFARM_SLURM_DIR:-/tmp/volfarm-slurm}
CTLD_PORT=${VOLFARM_SLURM_PORT:-16817}
SLURMD_PORT=$((CTLD_PORT + 1))
NODE=$(hostname -s)
CONF=$DIR/slurm.conf

die() { echo "local-cluster: $*" >&2; exit 1; }

pid_of() { [ -f "$1" ] && cat "$1" 2>/dev/null || true; }

alive() { local p; p=$(pid_of "$1"); [ -n "$p" ] && kill -0 "$p" 2>/dev/null; }

stop_pidfile() {
  local p; p=$(pid_of "$1")
  [ -n "$p" ] || return 0
  kill "$p" 2>/dev/null || true
  for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || return 0; sleep 0.1; done
  kill -9 "$p" 2>/dev/null || true
}

write_conf() {
  local cpus mem
  cpus=$(nproc)
  [ "$cpus" -ge 4 ] || cpus=4  # room for 4-rank tasks on small machines (config_overrides)
  mem=$(awk '/MemTotal/ {print int($2 / 1024 * 0.8)}' /proc/meminfo)
  cat > "$CONF" <<CONF
# Written by deploy/slurm/local-cluster.sh: a single-node cluster for tests.
ClusterName=volfarm-local
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$DIR/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=pmix
SwitchType=switch/none
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmdParameters=config_overrides
ReturnToService=2
KillWait=2
MinJobAge=600
InactiveLimit=0
JobCompType=jobcomp/filetxt
JobCompLoc=$DIR/log/jobcomp.txt
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=render Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
CONF
}

up() {
  [ "$(id -u)" -eq 0 ] || die "run it as root (SlurmUser=root, munge as root)"
  for p in munged slurmctld slurmd sbatch squeue scontrol; do
    command -v "$p" >/dev/null || die "$p is missing: apt-get install slurm-wlm munge (deploy/install-deps.sh)"
  done
  if alive "$DIR/slurmctld.pid" && alive "$DIR/slurmd.pid"; then
    echo "local-cluster: already up; export SLURM_CONF=$CONF"
    return 0
  fi
  down quiet
  mkdir -p "$DIR"/{state,spool,log,munge}
  chmod 0700 "$DIR" "$DIR/munge"
  # munge: its own key (root, 0400), socket, pid, seed and log.
  dd if=/dev/urandom of="$DIR/munge/munge.key" bs=1024 count=1 status=none
  chmod 0400 "$DIR/munge/munge.key"
  munged --force --key-file="$DIR/munge/munge.key" --socket="$DIR/munge/munge.socket" \
    --pid-file="$DIR/munge/munged.pid" --seed-file="$DIR/munge/munged.seed" --log-file="$DIR/log/munged.log"
  write_conf
  export SLURM_CONF=$CONF
  slurmctld -f "$CONF"
  slurmd -f "$CONF" -N "$NODE"
  # Up when the node takes jobs (about a second).
  for _ in $(seq 100); do
    state=$(scontrol -o show node "$NODE" 2>/dev/null | sed -n 's/.*State=\([A-Z+_]*\).*/\1/p')
    case "$state" in
      IDLE*|MIXED*|ALLOCATED*) echo "local-cluster: up ($NODE $state); export SLURM_CONF=$CONF"; return 0 ;;
      DOWN*|DRAIN*) scontrol update nodename="$NODE" state=resume >/dev/null 2>&1 || true ;;
    esac
    sleep 0.1
  done
  echo "local-cluster: the node did not come up; logs:" >&2
  tail -n 20 "$DIR/log/slurmctld.log" "$DIR/log/slurmd.log" >&2 || true
  down quiet
  exit 1
}

down() {
  # Jobs first, so that slurmd ends their processes.
  if alive "$DIR/slurmctld.pid"; then
    SLURM_CONF=$CONF scancel --quiet --full --user=root 2>/dev/null || true
    SLURM_CONF=$CONF timeout 10 bash -c 'while [ -n "$(squeue -h 2>/dev/null)" ]; do sleep 0.2; done' || true
  fi
  stop_pidfile "$DIR/slurmd.pid"
  stop_pidfile "$DIR/slurmctld.pid"
  stop_pidfile "$DIR/munge/munged.pid"
  rm -rf "$DIR"
  [ "${1:-}" = quiet ] || echo "local-cluster: down"
}

status() {
  if alive "$DIR/slurmctld.pid"; then
    SLURM_CONF=$CONF sinfo
    SLURM_CONF=$CONF squeue
  else
    echo "local-cluster: not running"
    return 1
  fi
}

case "${1:-}" in
  up) up ;;
  down) down ;;
  status) status ;;
  *) echo "usage: $0 up|down|status" >&2; exit 2 ;;
esac
