#!/usr/bin/env bash
# What one render of the accuracy estimate costs a rank, fitted as a fixed part
# plus a part per sample (CPU ms = a + b samples, least squares), per
# classification, for two farm-render binaries alternated in one sitting
# (before / after a change of the renders' fixed cost). Each job runs on 2
# ranks with --log-level debug; GroupPilot logs every estimate render:
# "estimate: render WxH SETTING: N samples, X CPU ms, Y ms (this rank)". The
# job CPU of every rank (/usr/bin/time) and the statistics' estimate share are
# printed beside.
#   bench/estimate_render_fit.sh BEFORE_FARM_RENDER AFTER_FARM_RENDER ROUNDS JOB.xml...
set -euo pipefail
before=$1 after=$2 rounds=$3
shift 3
out=$(mktemp -d)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
echo "sitting: $(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg) at the start"
echo
echo "| job | binary | round | job CPU s (every rank) | the statistics: the estimate's work |"
echo "| --- | --- | --- | --- | --- |"
for i in $(seq "$rounds"); do
  for job in "$@"; do
    name=$(basename "$job" .xml)
    for which in before after; do
      bin=$before; [[ $which == after ]] && bin=$after
      log="$out/$name-$which-$i.log"
      /usr/bin/time -f 'TIME %U %S %e' mpirun --oversubscribe --quiet -np 2 "$bin" "$job" -o "$out/$name-$which.png" \
        --log-level debug >"$log" 2>&1 || { echo "farm-render failed, see $log" >&2; tail -5 "$log" >&2; exit 1; }
      cpu=$(awk '/^TIME/ {printf "%.2f", $2 + $3}' "$log")
      work=$(sed -n 's/.*; its work \([^;]*\);.*/\1/p' "$log")
      printf '| %s | %s | %s | %s | %s |\n' "$name" "$which" "$i" "$cpu" "${work:-none}"
    done
  done
done
echo
for which in before after; do
  cat "$out"/*-"$which"-*.log | sed -n 's/.*estimate: render [0-9x]* step [^,]*, classification \([a-z]*\), termination [^:]*: \([0-9]*\) samples, \([0-9.]*\) CPU ms.*/\1 \2 \3/p' |
    awk -v which="$which" '
      { n[$1]++; x = $2; y = $3; sx[$1] += x; sy[$1] += y; sxx[$1] += x * x; sxy[$1] += x * y; all[$1] = all[$1] " " y }
      END {
        for (c in n) {
          d = n[c] * sxx[c] - sx[c] * sx[c]
          b = d > 0 ? (n[c] * sxy[c] - sx[c] * sy[c]) / d : 0
          a = (sy[c] - b * sx[c]) / n[c]
          printf "%s, %s: %d renders (a rank each), %.2f ms fixed + %.1f ns per sample; mean %.2f CPU ms, %.0f samples\n", which, c, n[c], a, 1e6 * b, sy[c] / n[c], sx[c] / n[c]
        }
      }'
done
echo
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg), $(date -u '+%H:%M UTC')"
rm -rf "$out"
