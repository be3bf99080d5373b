#!/usr/bin/env bash
# A still's own-setting estimate (the "estimated psnr" of a job without a
# target, what the explorer's render this view reports) against its measured
# error: the PSNR of its 8-bit PNG against the converged render of the same job
# (step 1/16, pre-integrated, no early termination; ffmpeg's psnr filter on
# RGB), and the estimate's work from the statistics, for two farm-render
# binaries alternated in one sitting (before / after a change of the estimate).
#   bench/still_estimates.sh BUILD_DIR BEFORE_FARM_RENDER AFTER_FARM_RENDER [OUT_DIR]
# Stills: the four image examples (examples/brain.xml, marschner-lobb.xml,
# sphere-shells.xml, t1-head.xml; the scans converted by farm-convert as
# examples/convert-and-render.md says), the same t1-head from the pole
# (zenith 0) and straight along an axis (azimuth 0, zenith 90), and
# bench/estimate_cost.sh's two Taylor-Green stills; 2 ranks each.
set -euo pipefail
build=$1 before=$2 after=$3 out=${4:-$(mktemp -d)}
src=$(cd "$(dirname "$0")/.." && pwd)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mkdir -p "$out"
echo "sitting: $(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg) at the start"
"$build/tools/farm-convert" /usr/share/doc/libvolpack1-dev/examples/brainsmall.den -o "$out/brain.vdb" \
  --dims 128,128,84 --type uint8 --header-bytes 62 --spacing 1,1,1.5 --threshold 10 >/dev/null
"$build/tools/farm-convert" /usr/share/doc/insighttoolkit5-examples/examples/Data/KmeansTest_T1UCharRaw.nii.gz \
  -o "$out/t1.vdb" --grid t1 >/dev/null
for e in brain marschner-lobb sphere-shells t1-head; do
  sed -e "s#path=\"brain.vdb\"#path=\"$out/brain.vdb\"#" -e "s#path=\"t1.vdb\"#path=\"$out/t1.vdb\"#" \
    "$src/examples/$e.xml" >"$out/$e.xml"
done
# t1-head from other views: its first keyframe's angles replaced.
sed -E '0,/<keyframe /s#<keyframe ([^>]*)azimuth="[^"]*"#<keyframe \1azimuth="0"#; 0,/<keyframe /s#<keyframe ([^>]*)zenith="[^"]*"#<keyframe \1zenith="0"#' \
  "$out/t1-head.xml" >"$out/t1-head-pole.xml"
sed -E '0,/<keyframe /s#<keyframe ([^>]*)azimuth="[^"]*"#<keyframe \1azimuth="0"#; 0,/<keyframe /s#<keyframe ([^>]*)zenith="[^"]*"#<keyframe \1zenith="90"#' \
  "$out/t1-head.xml" >"$out/t1-head-axis.xml"
# bench/estimate_cost.sh's two stills, as it writes them (it runs nothing with ONLY matching no run).
ONLY='^$' "$src/bench/estimate_cost.sh" "$build" 0 "$out/cost" >/dev/null
for s in still-256 still-64; do cp "$out/cost/$s-on.xml" "$out/$s.xml"; done
# The converged render of a job: its <quality> replaced (or added).
converged() {
  local q='<quality step="0.0625" classification="preintegrated" early-termination="1" interpolation="trilinear" estimate="false"/>'
  if grep -q '<quality ' "$1"; then sed "s#<quality [^>]*/>#$q#" "$1"; else sed "s#<image #$q<image #" "$1"; fi
}
render() {  # binary job.xml out.png log
  /usr/bin/time -f 'TIME %U %S %e' mpirun --oversubscribe --quiet -np 2 "$1" "$2" -o "$3" >"$4" 2>&1 ||
    { echo "farm-render failed, see $4" >&2; tail -5 "$4" >&2; exit 1; }
}
psnr() { ffmpeg -nostdin -loglevel info -i "$1" -i "$2" -lavfi "[0]format=gbrp[a];[1]format=gbrp[b];[a][b]psnr" -f null - 2>&1 |
  sed -n 's/.*PSNR .* average:\([0-9.inf]*\).*/\1/p'; }
echo
echo "| still | pilot | estimated psnr | measured psnr | estimate - measured | the estimate's work (statistics) | job CPU s (every rank) |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
for s in brain marschner-lobb sphere-shells t1-head t1-head-pole t1-head-axis still-256 still-64; do
  converged "$out/$s.xml" >"$out/$s-converged.xml"
  render "$after" "$out/$s-converged.xml" "$out/$s-converged.png" "$out/$s-converged.log"
  for which in before after; do
    bin=$before; [[ $which == after ]] && bin=$after
    render "$bin" "$out/$s.xml" "$out/$s-$which.png" "$out/$s-$which.log"
    est=$(sed -n 's/^estimated psnr \([0-9.]*\) dB.*/\1/p' "$out/$s-$which.log")
    work=$(sed -n 's/.*; its work \([^;]*\);.*/\1/p' "$out/$s-$which.log")
    cpu=$(awk '/^TIME/ {printf "%.2f", $2 + $3}' "$out/$s-$which.log")
    measured=$(psnr "$out/$s-$which.png" "$out/$s-converged.png")
    diff=$(awk -v e="$est" -v m="$measured" 'BEGIN { if (m == "inf") print "-"; else printf "%+.1f", e - m }')
    printf '| %s | %s | %s | %s | %s | %s | %s |\n' "$s" "$which" "$est" "$measured" "$diff" "$work" "$cpu"
  done
  cmp -s "$out/$s-before.png" "$out/$s-after.png" || echo "  ($s: the two PNGs differ)"
done
echo
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg), $(date -u '+%H:%M UTC')"
