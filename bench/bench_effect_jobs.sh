#!/usr/bin/env bash
# What each scene effect costs in a whole job as a user runs it (issue 24's
# goals; docs/benchmarks.md, "Scene effects"): farm-render on a 12-frame
# 512x512 orbit of Taylor-Green 128^3 at step 0.5, the render time of the
# statistics, x the same job plain. bench_effect_frames times
# FrameRenderer::render frame by frame; this is the job, setup included.
#   bench/bench_effect_jobs.sh [BUILD_DIR] [OUT_DIR]
# Single-threaded runs pinned to one core (taskset), the effects alternating,
# the fastest of ROUNDS rounds; a still of each is left in OUT_DIR to look at.
#   ROUNDS=3, CORE=0, STEP=0.5, EFFECTS="plain phong light shadows iso iso-translucent" choose the sitting
#   ("pre": pre-integrated classification, plain otherwise);
#   FARM_ARGS="--marcher scalar" passes options to farm-render.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/.." && pwd)
build=${1:-$repo/build/release}
out=${2:-$PWD/effect-jobs}
farm=$build/worker/farm-render
[ -x "$farm" ] || { echo "bench_effect_jobs: build first ($farm)" >&2; exit 2; }
mkdir -p "$out"
light='<light type="scene" direction="0.3 -0.5 -1"/>'
# effect NAME -> the <effects> element and the <scene> children (| <quality> attributes)
effect() {
  case $1 in
    plain) echo '|';;
    pre) echo '||classification="preintegrated"';;
    phong) echo '<effects shading="phong"/>|';;
    light) echo "<effects shading=\"phong\"/>|$light";;
    shadows) echo "<effects shading=\"phong\"/>|$light<shadows step=\"1\"/>";;
    iso) echo '|<isosurface value="0.55" normalized="true"/>';;
    iso-translucent) echo '|<isosurface value="0.55" normalized="true" opacity="0.4"/>';;
    *) echo "bench_effect_jobs: unknown effect $1" >&2; exit 2;;
  esac
}
# job NAME KIND EFFECT
job() {
  local e fx scene body
  e=$(effect "$3") fx=${e%%|*} scene=${e#*|}
  local quality=${scene#*|}
  [ "$quality" = "$scene" ] && quality=
  scene=${scene%%|*}
  [ -n "$scene" ] && scene="<scene>$scene</scene>"
  body='<image width="512" height="512" format="raw"/>'
  [ "$2" = video ] && body='<video width="512" height="512" fps="24" duration="0.5" bitrate="4M" codec="h264" container="mkv"/>'
  local k='<range index="2" alpha="0.15"/><range index="4" alpha="0.5"/><range index="5" alpha="0.9"/>'
  cat > "$out/$1.xml" <<XML
<job kind="$2" name="$1"><dataset source="gen:taylor-green" resolution="128" timesteps="1"/>
  <quality step="${STEP:-0.5}" $quality/>$fx<transfer curves="6" sigma="0.05"/>$scene
  $body
  <keyframe azimuth="30" zenith="65">$k</keyframe>
  $([ "$2" = video ] && echo "<keyframe azimuth=\"150\" zenith=\"65\">$k</keyframe>")
</job>
XML
}
effects=${EFFECTS:-plain phong light shadows iso iso-translucent} rounds=${ROUNDS:-3} core=${CORE:-0}
echo "load average at the start: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
rows=()
for e in $effects; do
  job "$e" image "$e"
  # shellcheck disable=SC2086
  "$farm" "$out/$e.xml" -o "$out/$e.raw" ${FARM_ARGS:-} >/dev/null 2>&1
  job "${e}_orbit" video "$e"
done
for round in $(seq "$rounds"); do
  for e in $effects; do
    # shellcheck disable=SC2086
    log=$(taskset -c "$core" "$farm" "$out/${e}_orbit.xml" -o "$out/orbit.mkv" --threads 1 ${FARM_ARGS:-} 2>&1) ||
      { echo "bench_effect_jobs: ${e}_orbit.xml failed: $log" >&2; exit 1; }
    rows+=("$e $(echo "$log" | awk '$1 == "render" && $3 == "s" { print $2 }')")
  done
done
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
printf '%s\n' "${rows[@]}" | awk '
  { if (!($1 in best) || $2 < best[$1]) best[$1] = $2; if (!($1 in seen)) { order[n++] = $1; seen[$1] = 1 } }
  END {
    print "| effect (Taylor-Green 128^3, 12 frames 512x512, 1 thread) | render s | x plain |"
    print "| --- | --- | --- |"
    for (i = 0; i < n; ++i) printf "| %s | %.3f | %s |\n", order[i], best[order[i]], ("plain" in best) ? sprintf("%.2f", best[order[i]] / best["plain"]) : "-"
  }'
