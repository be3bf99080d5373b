#!/usr/bin/env bash
# What each scene effect costs in a whole job as a user runs it (issue 24's
# goals; docs/benchmarks.md, "Scene effects"): farm-render on a 12-frame
# 512x512 orbit of Taylor-Green 128^3 at step 0.5, the render time of the
# statistics and the job's CPU time (user + system: what a loaded machine
# disturbs least), x the same job plain. bench_effect_frames times
# FrameRenderer::render frame by frame; this is the job, setup included.
#   bench/bench_effect_jobs.sh [BUILD_DIR] [OUT_DIR]
# Single-threaded runs pinned to one core (taskset), the effects alternating,
# the fastest of ROUNDS rounds; a still of each is left in OUT_DIR to look at.
#   ROUNDS=3, CORE=0, STEP=0.5, EFFECTS="plain phong light shadows iso iso-translucent" choose the sitting
#   ("pre": pre-integrated classification, plain otherwise; an effect NAME:GRADIENT shades with that gradient);
#   FARM_ARGS="--marcher scalar" passes options to farm-render;
#   AGAINST=OTHER/farm-render adds rows of another build in the same rounds
#   (before and after in one sitting): its AGAINST_EFFECTS (default: EFFECTS).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/.." && pwd)
build=${1:-$repo/build/release}
out=${2:-$PWD/effect-jobs}
farm=$build/worker/farm-render
[ -x "$farm" ] || { echo "bench_effect_jobs: build first ($farm)" >&2; exit 2; }
mkdir -p "$out"
light='<light type="scene" direction="0.3 -0.5 -1"/>'
# effect NAME[:GRADIENT] -> the <effects> element, the <scene> children and <quality> attributes, "|" between
# (GRADIENT: shading's <effects gradient>, e.g. shadows:central-differences)
effect() {
  case $1 in *:*) local g=${1#*:}; effect "${1%%:*}" | sed "s|shading=\"phong\"|shading=\"phong\" gradient=\"$g\"|"; return;; esac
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
against=${AGAINST:-}
[ -z "$against" ] || [ -x "$against" ] || { echo "bench_effect_jobs: AGAINST=$against is not a program" >&2; exit 2; }
# An effect's program: "e" this build's, "e@against" the other's.
farmOf() { case $1 in *@against) echo "$against";; *) echo "$farm";; esac; }
[ -z "$against" ] || for e in ${AGAINST_EFFECTS:-$effects}; do effects="$effects $e@against"; done
echo "load average at the start: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
rows=()
for e in $effects; do
  job "$e" image "${e%@against}"
  # shellcheck disable=SC2086
  "$(farmOf "$e")" "$out/$e.xml" -o "$out/$e.raw" ${FARM_ARGS:-} >/dev/null 2>&1
  job "${e}_orbit" video "${e%@against}"
done
for round in $(seq "$rounds"); do
  for e in $effects; do
    # shellcheck disable=SC2086
    log=$(/usr/bin/time -f "cpu %U %S" taskset -c "$core" "$(farmOf "$e")" "$out/${e}_orbit.xml" -o "$out/orbit.mkv" --threads 1 ${FARM_ARGS:-} 2>&1) ||
      { echo "bench_effect_jobs: ${e}_orbit.xml failed: $log" >&2; exit 1; }
    rows+=("$e $(echo "$log" | awk '$1 == "render" && $3 == "s" { r = $2 } $1 == "cpu" { c = $2 + $3 } END { print r, c }')")
  done
done
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
printf '%s\n' "${rows[@]}" | awk '
  # x the plain job of the same build
  function plainOf(e) { return e ~ /@against$/ ? "plain@against" : "plain" }
  {
    if (!($1 in best) || $2 < best[$1]) best[$1] = $2
    if (!($1 in cpu) || $3 < cpu[$1]) cpu[$1] = $3
    if (!($1 in seen)) { order[n++] = $1; seen[$1] = 1 }
  }
  function ratio(m, e) { return (plainOf(e) in m) ? sprintf("%.2f", m[e] / m[plainOf(e)]) : "-" }
  END {
    print "| effect (Taylor-Green 128^3, 12 frames 512x512, 1 thread) | render s | x plain | job CPU s | x plain |"
    print "| --- | --- | --- | --- | --- |"
    for (i = 0; i < n; ++i) printf "| %s | %.3f | %s | %.2f | %s |\n", order[i], best[order[i]], ratio(best, order[i]), cpu[order[i]], ratio(cpu, order[i])
  }'
