#!/usr/bin/env bash
# Render this view (issue 25's explorer goal: the full render of a 256^3
# volume into 512^2 on the page's canvas <= 1 s after the click): the browser
# test tests/explorer/render_view_test.py with a farm-scheduler on loopback
# (warm sessions, 2 ranks of one thread), headless Chromium clicking the
# page's button; the first click starts the session (cold), the ROUNDS after it
# are warm. Each click's times: on the page's server (its Server-Timing
# header) submit (parsed and queued by the scheduler), render (until the
# scheduler says done), fetch (the PNG into the set's results/); in the page
# (performance.now) request (the click to the answer: the three, the XML
# made, the HTTP request, the PNG's bytes), draw (decoded and on the
# canvas), click to shown.
#   bench/bench_render_view.sh BUILD_DIR [ROUNDS] [SITTINGS]
set -euo pipefail
build=$(cd "$1" && pwd)
rounds=${2:-10}
sittings=${3:-1}
src=$(cd "$(dirname "$0")/.." && pwd)
table=$(mktemp)
trap 'rm -f "$table"' EXIT
echo "sitting: $(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg) at the start"
for ((i = 1; i <= sittings; ++i)); do
  (cd "$src/tests/explorer" && VOLFARM_BINARY_DIR=$build VOLFARM_SOURCE_DIR=$src PYTHONDONTWRITEBYTECODE=1 \
     VOLFARM_RENDER_VIEW_ROUNDS=$rounds VOLFARM_RENDER_VIEW_TABLE=$table \
     /usr/bin/python3 -m unittest render_view_test.RenderView.test_render_this_view >/dev/null 2>&1) ||
    { echo "sitting $i: the test failed (run it alone to see why)"; exit 1; }
  echo "load average $(cut -d' ' -f1-3 /proc/loadavg) after sitting $i"
done
echo
cat "$table"
