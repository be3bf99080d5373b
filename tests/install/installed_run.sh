#!/usr/bin/env bash
# The installed tools from PREFIX alone (called by install_test.sh inside a
# mount namespace where the source and build trees are hidden; the current
# folder is the test's scratch folder): an example rendered, a sample set
# served by farm-client view and loaded in headless chromium, the demo tour
# through farm-scheduler. Every process is ours and has a time limit.
#   installed_run.sh PREFIX
set -euo pipefail
prefix=$1
bin=$prefix/bin
examples=$prefix/share/doc/volfarm/examples
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
fail() { echo "installed_run: FAIL: $*" >&2; exit 1; }
pids=()
stop_all() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; wait "$p" 2>/dev/null || true; done; }
trap stop_all EXIT

# 1. An example still, by farm-render alone (one rank).
timeout 300 "$bin/farm-render" "$examples/marschner-lobb.xml" -o still.png --threads 2 >render.log 2>&1 \
  || { cat render.log; fail "farm-render of the installed example"; }
[ "$(head -c 8 still.png | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "still.png is not a PNG"
# Each output records the version that made it: here the render statistics.
version=$("$bin/farm-render" --version | sed -n '1s/^farm-render (volfarm) //p')
[ -n "$version" ] || fail "farm-render --version: $("$bin/farm-render" --version)"
grep -qF "render statistics (this rank; volfarm $version):" render.log || fail "the statistics do not name volfarm $version"
echo "installed_run: rendered $examples/marschner-lobb.xml (volfarm $version)"

# 2. A sample set, served by the installed farm-client and its installed page,
# loaded in headless chromium: the page fills in the set's name from its manifest.
cat >samples.xml <<'XML'
<job kind="samples" name="installed-samples">
  <dataset source="gen:taylor-green" resolution="32" timesteps="2"/>
  <transfer curves="3" sigma="0.06"/>
  <samples zenith-steps="3" azimuth-steps="6" width="64" height="64"/>
</job>
XML
timeout 300 "$bin/farm-render" samples.xml -o set --threads 2 >samples.log 2>&1 || { cat samples.log; fail "samples job"; }
grep -qF "\"generator\": \"volfarm $version\"" set/manifest.json || fail "set/manifest.json does not name volfarm $version"
: >view.log
"$bin/farm-client" view set --no-open --stop-after 240 >view.log 2>&1 &
pids+=($!)
url=""
for _ in $(seq 200); do
  url=$(grep -oE 'http://127\.0\.0\.1:[0-9]+/' view.log | head -n 1 || true)
  [ -n "$url" ] && break
  sleep 0.1
done
[ -n "$url" ] || { cat view.log; fail "farm-client view printed no address"; }
timeout 120 chromium --headless=new --no-sandbox --disable-gpu-sandbox --use-angle=swiftshader \
  --enable-unsafe-swiftshader --user-data-dir="$PWD/chromium" --virtual-time-budget=20000 --dump-dom "$url" \
  >page.html 2>chromium.log || { tail -20 chromium.log; fail "chromium on $url"; }
grep -q '<span id="set-name">installed-samples' page.html \
  || { grep -o '<span id="set-name">[^<]*' page.html; grep -o '<div id="message"[^<]*<*[^<]*' page.html; fail "the page did not load the set's manifest"; }
timeout 120 chromium --headless=new --no-sandbox --disable-gpu-sandbox --use-angle=swiftshader \
  --enable-unsafe-swiftshader --user-data-dir="$PWD/chromium" --virtual-time-budget=20000 \
  --window-size=1280,900 --screenshot="$PWD/page.png" "$url" >/dev/null 2>&1 || true
echo "installed_run: the explorer page at $url shows the set"

# 3. farm-scheduler with fresh keys, the demo tour submitted with farm-client and
# fetched (the scheduler finds farm-render and farm-assemble beside itself).
"$bin/farm-scheduler" keygen keys >/dev/null
"$bin/farm-client" keygen me >/dev/null
cp me/client.pub keys/clients/test.pub
"$bin/farm-scheduler" --listen 'tcp://127.0.0.1:*' --endpoint-file endpoint --db queue.sqlite \
  --data-root "$examples" --output-root jobs --keys keys --ranks 2 --stop-after 900 >scheduler.log 2>&1 &
pids+=($!)
for _ in $(seq 200); do [ -s endpoint ] && break; sleep 0.1; done
[ -s endpoint ] || { cat scheduler.log; fail "farm-scheduler did not start"; }
timeout 900 "$bin/farm-client" --server "$(cat endpoint)" --server-key keys/server.pub --key me \
  submit "$examples/taylor-green-tour.xml" --chunk 100 --fetch tour.mkv >client.log 2>&1 \
  || { cat client.log; tail -30 scheduler.log; fail "the tour through farm-scheduler"; }
frames=$(ffprobe -v error -select_streams v:0 -count_packets -show_entries stream=nb_read_packets -of csv=p=0 tour.mkv)
[ "$frames" = 200 ] || fail "tour.mkv has $frames frames, not 200"
tag=$(ffprobe -v error -show_entries format_tags=VOLFARM_VERSION -of csv=p=0 tour.mkv)
[ "$tag" = "$version" ] || fail "tour.mkv's VOLFARM_VERSION is '$tag', not '$version'"
"$bin/farm-client" --server "$(cat endpoint)" --server-key keys/server.pub --key me status 1 >status.log 2>&1 || true
grep -qxF "accepted by volfarm $version" status.log || { cat status.log; fail "the job row does not name volfarm $version"; }
echo "installed_run: the tour through the installed farm-scheduler: tour.mkv, $frames frames"
