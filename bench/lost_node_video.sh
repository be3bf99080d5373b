#!/usr/bin/env bash
# A node lost under a running video job, to watch (docs/scaling.md; the same checks, automated, are
# the ALostNode.* tests): the demo tour (200 frames 640x360) through farm-scheduler on 2 simulated
# nodes, tasks of 50 frames on 4 ranks (node1:2 + node2:2); while the second task runs, node2 is
# crashed (fail-node) or cut off (cut-node); prints the status before, at the retry and at the end,
# the seconds from the failure to the retry's launch, ffprobe of the fetched video and the
# scheduler's lines on the lost node. As root; its cluster and farm live under BUILD_DIR.
#
#   bench/lost_node_video.sh [fail-node|cut-node] [slurm|local] [BUILD_DIR]
set -uo pipefail
src=$(cd "$(dirname "$0")/.." && pwd); how=${1:-fail-node}; launcher=${2:-slurm}; b=${3:-$src/build/release}
w=$b/lost-node-$launcher-$how; rm -rf "$w"; mkdir -p "$w/data"
export VOLFARM_SLURM_DIR=$b/lost-node-cluster
cl() { bash "$src/deploy/slurm/local-cluster.sh" "$@"; }
cl up --nodes 2 --cpus 2 --slurmd-timeout 5 --share $b --share $src >&2


export SLURM_CONF=$VOLFARM_SLURM_DIR/slurm.conf
head=$(cl head-address)
$b/scheduler/farm-scheduler keygen "$w/keys" >/dev/null
$b/client/farm-client keygen "$w/me" >/dev/null; cp "$w/me/client.pub" "$w/keys/clients/me.pub"
if [ "$launcher" = slurm ]; then la=(--launcher slurm); else la=(--hosts node1:2,node2:2 --mpirun-args "$(cl mpirun-args --no-host)"); fi
$b/scheduler/farm-scheduler --listen tcp://127.0.0.1:* --endpoint-file "$w/endpoint" --worker-listen "tcp://$head:*" \
  --db "$w/queue.sqlite" --data-root "$w/data" --output-root "$w/out" --keys "$w/keys" \
  --ranks 4 --ranks-per-task 4 --threads-per-rank 1 --chunk-frames 50 --heartbeat 1 "${la[@]}" > "$w/scheduler.log" 2>&1 &
spid=$!
for i in $(seq 50); do [ -s "$w/endpoint" ] && break; sleep 0.2; done
fc() { $b/client/farm-client --server "$(cat "$w/endpoint")" --server-key "$w/keys/server.pub" --key "$w/me" "$@"; }
id=$(fc submit "$src/examples/taylor-green-tour.xml" | awk '{print $NF}')
echo "submitted job $id ($(date -u +%T), load $(cut -d' ' -f1-3 /proc/loadavg))"
# Wait until the second task runs on node1 and node2 with some frames done.
s=""
for i in $(seq 600); do
  s=$(fc status "$id")
  if echo "$s" | grep -qE '^1 +render .*running.* [1-9][0-9]*/50 +node1'; then break; fi
  sleep 0.5
done
echo "--- status before the failure"; echo "$s"
t0=$(date +%s.%N); echo "--- $(date -u +%T.%N | cut -c1-12): $how node2"; cl "$how" node2
for i in $(seq 900); do
  if grep -q "attempt 2: launched" "$w/scheduler.log"; then
    echo "--- retry launched $(echo "$(date +%s.%N) - $t0" | bc) s after the failure"; break; fi
  sleep 0.2
done
fc status "$id"
fc watch "$id" > "$w/watch.txt" 2>&1; echo "watch exit $?"
echo "--- status at the end"; fc status "$id"
fc fetch "$id" -o "$w/tour.mkv"
ffprobe -v error -count_frames -show_entries stream=codec_name,width,height,nb_read_frames -show_entries format=duration -of compact "$w/tour.mkv"
ffmpeg -v error -y -ss 3 -i "$w/tour.mkv" -frames:v 1 "$w/frame-3s.png"  # rendered by the retry
echo "a frame of the retried task: $w/frame-3s.png"
echo "--- the scheduler's log, the lost node and the retry"
grep -E "lost|attempt|launched|quarantine|job $id" "$w/scheduler.log" | cut -c1-260
kill "$spid"; wait "$spid" 2>/dev/null
cl heal-node node2 >/dev/null 2>&1; cl down >/dev/null 2>&1
echo "outputs kept in $w"

