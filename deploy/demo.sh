#!/usr/bin/env bash
# The whole system on this machine: installs what is missing, builds, starts a
# farm-scheduler on loopback with fresh CURVE keys, submits the demo tour
# (examples/taylor-green-tour.xml, the built-in Taylor-Green vortex) with
# farm-client, which checks it, shows the progress bar and fetches the video
# into out/taylor-green-tour.mkv; then two stills through the same queue, and
# the scheduler stops. Everything the farm wrote is under out/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh --target farm-render farm-assemble farm-scheduler farm-client farm-convert farm-recolor
# OpenMPI refuses root unless told; CI and containers run as root.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
bin=build/release
demo=out/demo
rm -rf "$demo"
mkdir -p "$demo"

# Fresh keys: the server's pair, and this user's, allowed by the server.
"$bin/scheduler/farm-scheduler" keygen "$demo/keys" >/dev/null
"$bin/client/farm-client" keygen "$demo/me" >/dev/null
cp "$demo/me/client.pub" "$demo/keys/clients/demo.pub"

# The scheduler: loopback, a port the system picks, 2 ranks, datasets named
# relative to examples/. --stop-after is only a safety net for this script.
"$bin/scheduler/farm-scheduler" --listen 'tcp://127.0.0.1:*' --endpoint-file "$demo/endpoint" \
  --db "$demo/queue.sqlite" --data-root examples --output-root "$demo/jobs" --keys "$demo/keys" \
  --ranks 2 --stop-after 3600 >"$demo/scheduler.log" 2>&1 &
scheduler=$!
trap 'kill "$scheduler" 2>/dev/null || true; wait "$scheduler" 2>/dev/null || true' EXIT
for _ in $(seq 100); do [ -s "$demo/endpoint" ] && break; sleep 0.1; done
[ -s "$demo/endpoint" ] || { cat "$demo/scheduler.log"; exit 1; }
client=("$bin/client/farm-client" --server "$(cat "$demo/endpoint")" --server-key "$demo/keys/server.pub" --key "$demo/me")
echo "demo: farm-scheduler $scheduler on $(cat "$demo/endpoint") (log: $demo/scheduler.log)"

# The tour: 200 frames in chunks of 50 (4 render tasks and a final encode).
rm -f out/taylor-green-tour.mkv
"${client[@]}" submit examples/taylor-green-tour.xml --chunk 50 --fetch out/taylor-green-tour.mkv
# Two stills, submitted together, watched and fetched one after the other.
ids=()
for still in marschner-lobb sphere-shells; do
  id=$("${client[@]}" submit "examples/$still.xml" | tail -n 1 | awk '{print $NF}')
  ids+=("$id:$still")
done
for entry in "${ids[@]}"; do
  id=${entry%%:*} still=${entry#*:}
  "${client[@]}" watch "$id"
  rm -f "out/$still.png"
  "${client[@]}" fetch "$id" -o "out/$still.png"
done
"${client[@]}" list

kill "$scheduler"
wait "$scheduler" 2>/dev/null || true
trap - EXIT
echo "demo: wrote out/taylor-green-tour.mkv and stills in out/; the scheduler stopped"
