#!/usr/bin/env bash
# A Slurm cluster on this machine, for tests and for trying the farm's
# launchers and batch scripts across nodes. As root.
#
#   local-cluster.sh up                    one node: this machine (munge, slurmctld, slurmd)
#   local-cluster.sh up --nodes N          N simulated nodes, node1 .. nodeN (below)
#       [--cpus C] [--memory SIZE] [--shm SIZE] [--slurmd-timeout S] [--share PATH]...
#   local-cluster.sh mpirun-args [--no-host]   mpirun options that place ranks on the nodes
#   local-cluster.sh head-address          where the nodes reach this machine (the head node)
#   local-cluster.sh nodes                 the nodes: NAME ADDRESS STATE, one a line
#   local-cluster.sh on NAME COMMAND...    run a command on a node
#   local-cluster.sh fail-node NAME        a crash: everything on the node dies at once
#   local-cluster.sh cut-node NAME         a partition: its link goes down on both ends
#   local-cluster.sh heal-node NAME        undoes a cut; after a fail, brings the node back empty
#   local-cluster.sh set-node NAME [--memory SIZE|none] [--shm SIZE] [--rate RATE|none]
#   local-cluster.sh status | down
#
# Everything lives under $VOLFARM_SLURM_DIR (default /tmp/volfarm-slurm): its
# own munge key and socket, slurm.conf, state, spool and logs; nothing under
# /etc is touched, so a real Slurm on the machine is left alone. Clients find
# it through SLURM_CONF=$VOLFARM_SLURM_DIR/slurm.conf (`up` prints the line).
#
# A simulated node (shared/STACK.md, "Several nodes on one machine") is a set
# of Linux namespaces (network, UTS, IPC, mount, PID) with its own hostname, a
# veth into a bridge of this machine, a private tmpfs on /tmp and on /dev/shm,
# its own /etc/hosts, and a memory cgroup (--memory: the node's RAM). The
# state folder, and every --share PATH, stay visible on the nodes when they lie
# under /tmp (bound back into the private /tmp), so binaries and outputs
# there are shared like a cluster's shared file system. slurmctld and munged
# run here, in the root namespaces; one slurmd per node, inside it. mpirun
# reaches the nodes through an rsh agent that enters their namespaces.
#
# Every name a cluster makes (bridge, veths, subnet, ports, cgroups) is
# derived from its state folder and checked free, so two clusters (two build
# trees' test suites) run side by side; `down` removes all of it.
#
# Slurm settings are the ones measured to work on these Debian 12 machines
# (shared/STACK.md): proctrack/linuxproc and task/none (the cgroup plugins fail
# in containers), MpiDefault=pmix (srun --mpi=pmix; Debian's OpenMPI has no
# PMI-2 client), SlurmUser=root, munge's key owned by root with mode 0400,
# batch_sched_delay=0 (no 3 s start grid); SlurmdTimeout short (10 s), so a
# lost node is DOWN within seconds.
set -euo pipefail

DIR=$(realpath -m "${VOLFARM_SLURM_DIR:-/tmp/volfarm-slurm}")
CONF=$DIR/slurm.conf
ENVFILE=$DIR/cluster.env
CGROUP_ROOT=/sys/fs/cgroup/memory

die() { echo "local-cluster: $*" >&2; exit 1; }
say() { echo "local-cluster: $*"; }

pid_of() { [ -f "$1" ] && cat "$1" 2>/dev/null || true; }
# A process that runs (a zombie whose parent has not reaped it has ended).
running() {
  local s
  [ -n "$1" ] && s=$(sed -n 's/.*) \(.\).*/\1/p' "/proc/$1/stat" 2>/dev/null) && [ -n "$s" ] && [ "$s" != Z ]
}
alive() { running "$(pid_of "$1")"; }

stop_pidfile() {
  local p; p=$(pid_of "$1")
  [ -n "$p" ] || return 0
  kill "$p" 2>/dev/null || true
  for _ in $(seq 50); do running "$p" || return 0; sleep 0.1; done
  kill -9 "$p" 2>/dev/null || true
}

# Sizes as mount and cgroups take them: 64M, 2G, 512K, or bytes.
bytes_of() {
  local s=$1 n unit
  n=${s%[KkMmGgTt]}; unit=${s#"$n"}
  [[ $n =~ ^[0-9]+$ ]] || die "not a size: $s (e.g. 512M, 2G)"
  case $unit in
    '') echo "$n" ;; [Kk]) echo $((n << 10)) ;; [Mm]) echo $((n << 20)) ;; [Gg]) echo $((n << 30)) ;; [Tt]) echo $((n << 40)) ;;
  esac
}

load_env() {
  [ -f "$ENVFILE" ] || die "no cluster under $DIR (local-cluster.sh up; VOLFARM_SLURM_DIR names the folder)"
  # shellcheck disable=SC1090
  . "$ENVFILE"
}

multi() { [ "${NODES:-0}" -gt 0 ]; }

# --- names ------------------------------------------------------------------

port_free() { [ -z "$(ss -Htln "sport = :$1" 2>/dev/null)" ]; }

# An id from the state folder (and a salt, when that id's names are taken):
# the bridge vf<id>br, veths vf<id>nK / vf<id>pK, subnet 10.A.B.0/24, Slurm
# ports, cgroups volfarm-<id>-nodeK. Chosen under a lock, so two `up`s at once
# cannot take the same.
choose_names() {
  local salt=0 id a b port
  exec 9</tmp
  flock 9
  while :; do
    id=$(printf '%s:%s' "$DIR" "$salt" | sha1sum | cut -c1-6)
    a=$((200 + 0x${id:0:2} % 50)); b=$((0x${id:2:2}))
    port=$((20000 + (0x${id:2:4} % 10000) * 2))
    salt=$((salt + 1))
    [ "$salt" -lt 200 ] || die "no free names for a cluster (200 tries)"
    port_free "$port" && port_free $((port + 1)) || continue
    if [ "$NODES" -gt 0 ]; then
      ip link show "vf${id}br" >/dev/null 2>&1 && continue
      ip -4 -o addr | grep -q " 10\.$a\.$b\." && continue
      ip -4 route | grep -q "^10\.$a\.$b\." && continue
    fi
    break
  done
  cat > "$ENVFILE" <<ENV
# Written by local-cluster.sh up: the names this cluster took.
ID=$id
NODES=$NODES
CPUS=$CPUS
NODE_MEMORY=$NODE_MEMORY
NODE_SHM=$NODE_SHM
SLURMD_TIMEOUT=$SLURMD_TIMEOUT
SUBNET=10.$a.$b
HEAD_IP=$( [ "$NODES" -gt 0 ] && echo "10.$a.$b.1" || echo 127.0.0.1 )
BRIDGE=vf${id}br
CTLD_PORT=$port
SLURMD_PORT=$((port + 1))
ENV
  if [ ${#SHARES[@]} -gt 0 ]; then printf 'SHARES=(%s)\n' "$(printf '%q ' "${SHARES[@]}")"; else echo 'SHARES=()'; fi >> "$ENVFILE"
  # The names are taken once the bridge exists and slurmctld listens: the lock is dropped then.
}

release_lock() { exec 9<&- 2>/dev/null || true; }

node_ip() { echo "$SUBNET.$((10 + ${1#node}))"; }
node_dir() { echo "$DIR/nodes/$1"; }
node_cgroup() { echo "$CGROUP_ROOT/volfarm-$ID-$1"; }
node_pid() { pid_of "$(node_dir "$1")/pid"; }
node_state() { cat "$(node_dir "$1")/state" 2>/dev/null || echo none; }
host_veth() { echo "vf${ID}n${1#node}"; }
# Fixed link-layer addresses, as a real node's NIC keeps its MAC when the node
# reboots: the other nodes' neighbour caches still hold a failed node's MAC
# when it comes back, and with a new one their packets to it vanish until
# those entries time out (launches on it fail with "Communication connection
# failure" for seconds after heal-node). Locally administered (02:...).
mac_of() {  # NAME|bridge  node|host
  local k part
  case $1 in bridge) k=0 part=255 ;; *) k=${1#node}; [ "$2" = node ] && part=0 || part=1 ;; esac
  printf '02:%s:%s:%s:%02x:%02x\n' "${ID:0:2}" "${ID:2:2}" "${ID:4:2}" "$part" "$k"
}

check_node() {
  [[ $1 =~ ^node[0-9]+$ ]] && [ -d "$(node_dir "$1")" ] || die "no node '$1' (nodes: $(node_names | tr '\n' ' '))"
}
node_names() { for k in $(seq "$NODES"); do echo "node$k"; done; }

# --- nodes ------------------------------------------------------------------

write_node_files() {
  # PID 1 of a node: its mounts, then it reaps orphans (bash does) until killed.
  cat > "$DIR/node-init.sh" <<'INIT'
#!/bin/bash
# PID 1 of a simulated node (local-cluster.sh): NAME STATE_DIR SHM_SIZE SHARE...
set -eu
name=$1 dir=$2 shm=$3; shift 3
hostname "$name"
mount --make-rprivate /
mount -t tmpfs -o "size=$shm,mode=1777" "shm-$name" /dev/shm
# A private /tmp; shared paths that lie under /tmp are bound back into it.
stage=$dir/nodes/$name/stage
mount -t tmpfs -o mode=1777 "tmp-$name" "$stage"
for p in "$@"; do
  case $p in /tmp/*) mkdir -p "$stage/${p#/tmp/}"; mount --bind "$p" "$stage/${p#/tmp/}" ;; esac
done
mount --move "$stage" /tmp
mount --bind "$dir/nodes/$name/hosts" /etc/hosts
echo up > "$dir/nodes/$name/ready"
trap '' TERM INT HUP
while :; do sleep 3600 & wait $! || true; done
INIT
  # mpirun's rsh agent (plm_rsh_agent): AGENT HOST COMMAND...
  cat > "$DIR/agent" <<AGENT
#!/bin/bash
# mpirun's rsh agent for the simulated nodes of $DIR: AGENT HOST COMMAND...
# Enters the node's namespaces and memory cgroup, as ssh would log in there.
host=\$1; shift
pid=\$(cat "$DIR/nodes/\$host/pid" 2>/dev/null) || { echo "\$host: no such node, or it is down" >&2; exit 255; }
[ -d "/proc/\$pid/ns" ] && kill -0 "\$pid" 2>/dev/null || { echo "\$host: the node is down" >&2; exit 255; }
echo \$\$ > "$CGROUP_ROOT/volfarm-$ID-\$host/cgroup.procs" 2>/dev/null || true
cwd=\$(printf %q "\$PWD")
exec nsenter -t "\$pid" -n -u -i -m -p -- /bin/sh -c "cd \$cwd 2>/dev/null || cd /; \$*"
AGENT
  chmod 0755 "$DIR/agent" "$DIR/node-init.sh"
}

write_hosts() {
  local f=$1 k
  {
    echo "127.0.0.1 localhost"
    echo "$HEAD_IP $(hostname -s)"
    for k in $(seq "$NODES"); do echo "$(node_ip "node$k") node$k"; done
  } > "$f"
}

start_node() {
  local name=$1 nd ip veth peer upid pid cg
  nd=$(node_dir "$name"); ip=$(node_ip "$name"); veth=$(host_veth "$name"); peer="vf${ID}p${name#node}"
  mkdir -p "$nd/stage"
  rm -f "$nd/ready" "$nd/pid"
  write_hosts "$nd/hosts"
  setsid unshare -nuimp --fork --mount-proc "$DIR/node-init.sh" "$name" "$DIR" "$NODE_SHM" "$DIR" "${SHARES[@]}" \
    > "$DIR/log/$name-init.log" 2>&1 < /dev/null &
  upid=$!
  for _ in $(seq 100); do [ -f "$nd/ready" ] && break; sleep 0.05; done
  [ -f "$nd/ready" ] || { cat "$DIR/log/$name-init.log" >&2; die "$name did not start"; }
  pid=$(cat "/proc/$upid/task/$upid/children" 2>/dev/null | awk '{print $1}')
  [ -n "$pid" ] || die "$name: cannot find its PID 1"
  echo "$pid" > "$nd/pid"
  echo "$upid" > "$nd/unshare.pid"
  # Its RAM: a memory cgroup (the agent puts everything started there into it).
  cg=$(node_cgroup "$name")
  if [ -d "$CGROUP_ROOT" ]; then
    mkdir -p "$cg"
    [ "$NODE_MEMORY" = 0 ] || echo "$(bytes_of "$NODE_MEMORY")" > "$cg/memory.limit_in_bytes"
    echo "$pid" > "$cg/cgroup.procs"
  fi
  # Its link: a veth into the bridge, eth0 inside.
  ip link add "$veth" address "$(mac_of "$name" host)" type veth peer name "$peer" address "$(mac_of "$name" node)"
  ip link set "$peer" netns "$pid"
  ip link set "$veth" master "$BRIDGE" up
  nsenter -t "$pid" -n -- sh -c "ip link set lo up && ip link set $peer name eth0 && ip addr add $ip/24 dev eth0 && ip link set eth0 up"
  echo up > "$nd/state"
}

kill_node() {
  local name=$1 nd pid upid
  nd=$(node_dir "$name"); pid=$(node_pid "$name"); upid=$(pid_of "$nd/unshare.pid")
  if running "$pid"; then
    kill -9 "$pid" 2>/dev/null || true  # PID 1 of its namespace: the kernel kills everything in it
    for _ in $(seq 100); do running "$pid" || break; sleep 0.05; done
  fi
  for _ in $(seq 40); do running "$upid" || break; sleep 0.05; done
  rm -f "$nd/pid" "$nd/unshare.pid" "$nd/ready"
  ip link del "$(host_veth "$name")" 2>/dev/null || true  # gone with its namespace, normally
}

start_slurmd() {
  local name=$1
  "$DIR/agent" "$name" slurmd -f "$CONF" -N "$name"
  wait_slurmd_listens "$name" || die "$name's slurmd does not listen on port $SLURMD_PORT (logs in $DIR/log)"
}

# slurmctld may still call a crashed node IDLE when it comes back, so its state
# alone does not say that the new slurmd takes launches: its port must be open.
wait_slurmd_listens() {
  local pid
  pid=$(node_pid "$1")
  for _ in $(seq 200); do
    [ -n "$(nsenter -t "$pid" -n -- ss -Htln "sport = :$SLURMD_PORT" 2>/dev/null)" ] && return 0
    sleep 0.05
  done
  return 1
}

wait_node_in_slurm() {
  local name=$1 state
  for _ in $(seq 200); do
    state=$(SLURM_CONF=$CONF scontrol -o show node "$name" 2>/dev/null | sed -n 's/.*State=\([A-Z+_*]*\).*/\1/p')
    case "$state" in
      *DOWN*|*DRAIN*|*NOT_RESPONDING*|*\**)
        SLURM_CONF=$CONF scontrol update nodename="$name" state=resume >/dev/null 2>&1 || true ;;
      IDLE*|MIXED*|ALLOCATED*) return 0 ;;
    esac
    sleep 0.1
  done
  return 1
}

# --- Slurm ------------------------------------------------------------------

write_conf() {
  local cpus mem ctld k
  if multi; then
    cpus=$CPUS
    if [ "$NODE_MEMORY" != 0 ]; then mem=$(( $(bytes_of "$NODE_MEMORY") >> 20 ))
    else mem=$(awk -v n="$NODES" '/MemTotal/ {print int($2 / 1024 * 0.8 / n)}' /proc/meminfo); fi
    ctld="$(hostname -s)($HEAD_IP)"
  else
    cpus=$(nproc)
    [ "$cpus" -ge 4 ] || cpus=4  # room for 4-rank tasks on small machines (config_overrides)
    mem=$(awk '/MemTotal/ {print int($2 / 1024 * 0.8)}' /proc/meminfo)
    ctld="$(hostname -s)(127.0.0.1)"
  fi
  cat > "$CONF" <<CONF
# Written by deploy/slurm/local-cluster.sh: a cluster on this machine for tests.
ClusterName=volfarm-$ID
SlurmctldHost=$ctld
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$DIR/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool/%n
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/spool/%n/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd-%n.log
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
SlurmdTimeout=$SLURMD_TIMEOUT
MessageTimeout=5
KillWait=2
MinJobAge=600
InactiveLimit=0
JobRequeue=0
JobCompType=jobcomp/filetxt
JobCompLoc=$DIR/log/jobcomp.txt
CONF
  if multi; then
    for k in $(seq "$NODES"); do
      echo "NodeName=node$k NodeAddr=$(node_ip "node$k") CPUs=$cpus RealMemory=$mem State=UNKNOWN" >> "$CONF"
    done
    echo "PartitionName=render Nodes=node[1-$NODES] Default=YES MaxTime=INFINITE State=UP" >> "$CONF"
  else
    echo "NodeName=$(hostname -s) NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN" >> "$CONF"
    echo "PartitionName=render Nodes=$(hostname -s) Default=YES MaxTime=INFINITE State=UP" >> "$CONF"
  fi
}

start_munge() {
  dd if=/dev/urandom of="$DIR/munge/munge.key" bs=1024 count=1 status=none
  chmod 0400 "$DIR/munge/munge.key"
  munged --force --key-file="$DIR/munge/munge.key" --socket="$DIR/munge/munge.socket" \
    --pid-file="$DIR/munge/munged.pid" --seed-file="$DIR/munge/munged.seed" --log-file="$DIR/log/munged.log" 9<&-
}

# --- commands ---------------------------------------------------------------

up() {
  NODES=0 CPUS=2 NODE_MEMORY=0 NODE_SHM=256M SLURMD_TIMEOUT=10 SHARES=()
  while [ $# -gt 0 ]; do
    case $1 in
      --nodes) NODES=$2; shift 2 ;;
      --cpus) CPUS=$2; shift 2 ;;
      --memory) NODE_MEMORY=$2; bytes_of "$2" >/dev/null; shift 2 ;;
      --shm) NODE_SHM=$2; bytes_of "$2" >/dev/null; shift 2 ;;
      --slurmd-timeout) SLURMD_TIMEOUT=$2; shift 2 ;;
      --share) SHARES+=("$(realpath -m "$2")"); shift 2 ;;
      *) die "up: unknown option $1 (--nodes N --cpus C --memory SIZE --shm SIZE --slurmd-timeout S --share PATH)" ;;
    esac
  done
  [[ $NODES =~ ^[0-9]+$ ]] && [ "$NODES" -le 250 ] || die "--nodes takes 1 to 250"
  [ "$(id -u)" -eq 0 ] || die "run it as root (SlurmUser=root, munge as root, namespaces)"
  for p in munged slurmctld slurmd sbatch squeue scontrol ss; do
    command -v "$p" >/dev/null || die "$p is missing: apt-get install slurm-wlm munge (deploy/install-deps.sh)"
  done
  if [ "$NODES" -gt 0 ]; then
    for p in unshare nsenter ip; do command -v "$p" >/dev/null || die "$p is missing (util-linux, iproute2)"; done
  fi
  if [ -f "$ENVFILE" ] && alive "$DIR/slurmctld.pid"; then
    say "already up; export SLURM_CONF=$CONF"
    return 0
  fi
  down quiet
  mkdir -p "$DIR"/{state,spool,log,munge,nodes}
  chmod 0700 "$DIR/munge"
  choose_names
  # shellcheck disable=SC1090
  . "$ENVFILE"
  if multi; then
    ip link add "$BRIDGE" address "$(mac_of bridge)" type bridge  # fixed: not the lowest of its ports
    ip addr add "$HEAD_IP/24" dev "$BRIDGE"
    ip link set "$BRIDGE" up
  fi
  start_munge
  write_conf
  export SLURM_CONF=$CONF
  slurmctld -f "$CONF" 9<&-  # daemons must not keep the lock
  release_lock
  if multi; then
    write_node_files
    for name in $(node_names); do start_node "$name"; done
    for name in $(node_names); do start_slurmd "$name"; done
    for name in $(node_names); do
      wait_node_in_slurm "$name" || {
        echo "local-cluster: $name did not come up; logs:" >&2
        tail -n 20 "$DIR/log/slurmctld.log" "$DIR/log/slurmd-$name.log" >&2 || true
        down quiet; exit 1; }
    done
    say "up ($NODES nodes: $(node_names | tr '\n' ' ')head $HEAD_IP); export SLURM_CONF=$CONF"
  else
    slurmd -f "$CONF" -N "$(hostname -s)"
    wait_node_in_slurm "$(hostname -s)" || {
      echo "local-cluster: the node did not come up; logs:" >&2
      tail -n 20 "$DIR/log/slurmctld.log" "$DIR/log/slurmd-"*.log >&2 || true
      down quiet; exit 1; }
    say "up ($(hostname -s)); export SLURM_CONF=$CONF"
  fi
}

down() {
  if [ ! -f "$ENVFILE" ]; then
    rm -rf "$DIR"
    [ "${1:-}" = quiet ] || say "down"
    return 0
  fi
  # shellcheck disable=SC1090
  . "$ENVFILE"
  # Jobs first, so that slurmd ends their processes.
  if alive "$DIR/slurmctld.pid"; then
    SLURM_CONF=$CONF scancel --quiet --full --user=root 2>/dev/null || true
    SLURM_CONF=$CONF timeout 10 bash -c 'while [ -n "$(squeue -h -t R,CG,PD 2>/dev/null)" ]; do sleep 0.2; done' || true
  fi
  if multi; then
    for name in $(node_names); do kill_node "$name"; done
    ip link del "$BRIDGE" 2>/dev/null || true
    for name in $(node_names); do rmdir "$(node_cgroup "$name")" 2>/dev/null || true; done
  else
    for f in "$DIR"/spool/*/slurmd.pid; do [ -f "$f" ] && stop_pidfile "$f"; done
  fi
  stop_pidfile "$DIR/slurmctld.pid"
  stop_pidfile "$DIR/munge/munged.pid"
  rm -rf "$DIR"
  # Nothing it made may stay: links, cgroups, the daemons' ports (the nodes'
  # namespaces and /etc/hosts die with their processes). A killed process's
  # socket and cgroup go a moment after it: up to 3 s.
  local left
  for _ in $(seq 30); do
    left=$(leftovers)
    [ -n "$left" ] || break
    sleep 0.1
  done
  [ -z "$left" ] || die "down left: $left"
  [ "${1:-}" = quiet ] || say "down"
}

# What of this cluster's names is still taken (after `down`'s removal).
leftovers() {
  local cg
  if multi; then
    for cg in $(node_names); do rmdir "$(node_cgroup "$cg")" 2>/dev/null || true; done
    ip -o link show 2>/dev/null | grep -o "vf${ID}[a-z0-9]*" | sort -u | tr '\n' ' ' || true
    for cg in "$CGROUP_ROOT/volfarm-$ID-"*; do [ ! -e "$cg" ] || printf '%s ' "$cg"; done
  fi
  port_free "$CTLD_PORT" || printf "slurmctld's port %s " "$CTLD_PORT"
}

mpirun_args() {
  load_env
  multi || { [ "$(id -u)" -ne 0 ] || echo "--allow-run-as-root"; return 0; }
  local hosts="" name args
  for name in $(node_names); do hosts+="${hosts:+,}$name:$CPUS"; done
  args="--allow-run-as-root --bind-to none --mca plm_rsh_agent $DIR/agent --mca plm_rsh_no_tree_spawn 1"
  args+=" --mca oob_tcp_if_include $SUBNET.0/24 --mca btl_tcp_if_include $SUBNET.0/24"
  # The nodes share this machine's cores: a rank waiting for a message yields its core.
  args+=" --mca mpi_yield_when_idle 1"
  # A silent daemon (a partitioned node) is noticed in about 10 s, not minutes.
  args+=" --mca oob_tcp_keepalive_time 4 --mca oob_tcp_keepalive_intvl 2 --mca oob_tcp_keepalive_probes 3"
  [ "${1:-}" = --no-host ] || args+=" --host $hosts"
  echo "$args"
}

fail_node() {
  load_env; multi || die "fail-node needs simulated nodes (up --nodes N)"; check_node "$1"
  [ "$(node_state "$1")" != failed ] || { say "$1 has already failed"; return 0; }
  kill_node "$1"
  echo failed > "$(node_dir "$1")/state"
  say "$1 failed (everything on it was killed)"
}

link_state() {  # NAME up|down: both ends of its link
  local pid; pid=$(node_pid "$1")
  ip link set "$(host_veth "$1")" "$2"
  nsenter -t "$pid" -n -- ip link set eth0 "$2"
}

cut_node() {
  load_env; multi || die "cut-node needs simulated nodes (up --nodes N)"; check_node "$1"
  case $(node_state "$1") in
    up) link_state "$1" down; echo cut > "$(node_dir "$1")/state"; say "$1 cut off (its link is down on both ends)" ;;
    cut) say "$1 is already cut off" ;;
    *) die "$1 has failed: heal-node brings it back" ;;
  esac
}

heal_node() {
  load_env; multi || die "heal-node needs simulated nodes (up --nodes N)"; check_node "$1"
  case $(node_state "$1") in
    up) say "$1 is up" ;;
    cut)
      link_state "$1" up
      nsenter -t "$(node_pid "$1")" -n -- ip addr replace "$(node_ip "$1")/24" dev eth0
      echo up > "$(node_dir "$1")/state"
      # Slurm may have set it DOWN while it was cut: it takes jobs again when this returns.
      wait_node_in_slurm "$1" || die "$1 is reconnected but Slurm does not take it (logs in $DIR/log)"
      say "$1 reconnected" ;;
    failed)
      start_node "$1"
      start_slurmd "$1"
      wait_node_in_slurm "$1" || die "$1 came back but Slurm does not take it (logs in $DIR/log)"
      # Best effort: a one-task launch there works before this returns. (The
      # other nodes reach it at once: it kept its MAC, mac_of.)
      for _ in $(seq 20); do
        SLURM_CONF=$CONF timeout 10 srun --quiet -N1 -w "$1" -t 1 true >/dev/null 2>&1 && break
        sleep 0.5
      done
      say "$1 is back (empty)" ;;
  esac
}

set_node() {
  load_env; multi || die "set-node needs simulated nodes (up --nodes N)"
  local name=$1; shift; check_node "$name"
  [ "$(node_state "$name")" != failed ] || die "$name has failed"
  local pid veth; pid=$(node_pid "$name"); veth=$(host_veth "$name")
  while [ $# -gt 0 ]; do
    case $1 in
      --memory)
        if [ "$2" = none ]; then echo -1 > "$(node_cgroup "$name")/memory.limit_in_bytes"
        else echo "$(bytes_of "$2")" > "$(node_cgroup "$name")/memory.limit_in_bytes"; fi
        shift 2 ;;
      --shm) nsenter -t "$pid" -m -- mount -o "remount,size=$(bytes_of "$2")" /dev/shm; shift 2 ;;
      --rate)
        # tbf on both ends (each end shapes what it sends); no netem here, so no added latency.
        if [ "$2" = none ]; then
          tc qdisc del dev "$veth" root 2>/dev/null || true
          nsenter -t "$pid" -n -- tc qdisc del dev eth0 root 2>/dev/null || true
        else
          tc qdisc replace dev "$veth" root tbf rate "$2" burst 4mb latency 100ms
          nsenter -t "$pid" -n -- tc qdisc replace dev eth0 root tbf rate "$2" burst 4mb latency 100ms
        fi
        shift 2 ;;
      *) die "set-node: unknown option $1 (--memory SIZE|none --shm SIZE --rate RATE|none)" ;;
    esac
  done
}

nodes() {
  load_env
  if multi; then
    for name in $(node_names); do echo "$name $(node_ip "$name") $(node_state "$name")"; done
  else
    echo "$(hostname -s) 127.0.0.1 up"
  fi
}

on_node() {
  load_env; multi || die "'on' needs simulated nodes (up --nodes N)"
  local name=$1; shift; check_node "$name"
  [ $# -gt 0 ] || die "on $name: no command"
  exec "$DIR/agent" "$name" "$(printf '%q ' "$@")"
}

status() {
  if [ -f "$ENVFILE" ] && alive "$DIR/slurmctld.pid"; then
    nodes
    SLURM_CONF=$CONF sinfo
    SLURM_CONF=$CONF squeue
  else
    say "not running ($DIR)"
    return 1
  fi
}

cmd=${1:-}; [ $# -eq 0 ] || shift
case "$cmd" in
  up) up "$@" ;;
  down) down ;;
  status) status ;;
  mpirun-args) mpirun_args "$@" ;;
  head-address) load_env; echo "$HEAD_IP" ;;
  nodes) nodes ;;
  on) [ $# -ge 2 ] || die "usage: on NAME COMMAND..."; on_node "$@" ;;
  fail-node) [ $# -eq 1 ] || die "usage: fail-node NAME"; fail_node "$1" ;;
  cut-node) [ $# -eq 1 ] || die "usage: cut-node NAME"; cut_node "$1" ;;
  heal-node) [ $# -eq 1 ] || die "usage: heal-node NAME"; heal_node "$1" ;;
  set-node) [ $# -ge 1 ] || die "usage: set-node NAME [--memory SIZE|none] [--shm SIZE] [--rate RATE|none]"; set_node "$@" ;;
  *) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//' >&2; exit 2 ;;
esac
