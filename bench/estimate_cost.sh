#!/usr/bin/env bash
# What the accuracy estimate costs a user's job (issue 23: "the estimate itself
# takes no more than a few percent of the job's time: say how much"), measured
# on the path a job takes: farm-render under mpirun, the job as the example
# says (estimate on, the default) against the same job with estimate="false",
# alternated in one sitting, and once with a target. On a machine other work
# shares, wall seconds mostly measure waiting: the CPU seconds of every rank
# (mpirun's children, /usr/bin/time) are the work, and the statistics' own
# accounting (the estimate's CPU seconds and samples against the job's) is
# printed beside them.
#   bench/estimate_cost.sh BUILD_DIR [ROUNDS] [OUT_DIR]
# ONLY=REGEX (environment): only the runs whose name matches, e.g. ONLY=' on'.
# FARM_RENDER=PATH (environment): that farm-render instead of the build's (two
# builds compared in one sitting).
# Jobs: examples/taylor-green-tour.xml (200 frames),
# examples/samples-taylor-green.xml (360 views), a shadows orbit (12 frames
# 512x512 of Taylor-Green 128^3, phong, a scene light and shadows: the orbit of
# bench/bench_effect_jobs.sh) and two stills: Taylor-Green 256^3 into 512x512
# (the explorer's render this view) and 64^3 into 320x180 (bench_scheduler's
# still), each on 2 ranks.
set -euo pipefail
build=$1 rounds=${2:-2} out=${3:-$(mktemp -d)}
src=$(cd "$(dirname "$0")/.." && pwd)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mkdir -p "$out"
echo "sitting: $(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg) at the start"

# job.xml with its <quality .../> element replaced by $2.
with_quality() { sed "s#<quality [^>]*/>#$2#" "$1"; }

# name job.xml output -> one table row: CPU s, wall s, the accuracy line's work part.
run() {
  local name=$1 job=$2 output=$3
  [[ "$name" =~ ${ONLY:-.} ]] || return 0
  rm -rf "$output"
  local log="$out/$name.log"
  /usr/bin/time -f 'TIME %U %S %e' mpirun --oversubscribe --quiet -np 2 "${FARM_RENDER:-$build/worker/farm-render}" "$job" -o "$output" \
    >"$log" 2>&1 || { echo "farm-render failed, see $log" >&2; tail -5 "$log" >&2; exit 1; }
  local cpu wall work estimated pilot render
  cpu=$(awk '/^TIME/ {printf "%.2f", $2 + $3}' "$log")
  wall=$(awk '/^TIME/ {printf "%.2f", $4}' "$log")
  work=$(sed -n 's/.*; its work \([^;]*\);.*/\1/p' "$log")
  estimated=$(sed -n 's/^estimated psnr \([0-9.]* dB\).*/\1/p' "$log")
  pilot=$(sed -n 's/^accuracy: pilot \([0-9.]* s\).*/\1/p' "$log")
  render=$(awk '$1 == "render" && $3 == "s" {print $2 " s"; exit}' "$log")
  printf '| %s | %s | %s | %s | %s | %s | %s |\n' "$name" "$cpu" "$wall" "${render:--}" "${pilot:--}" \
    "${estimated:-none}" "${work:-none}"
}

tour="$src/examples/taylor-green-tour.xml"
samples="$src/examples/samples-taylor-green.xml"
own_tour=$(sed -n 's#.*\(<quality [^>]*\)/>.*#\1#p' "$tour")
own_samples=$(sed -n 's#.*\(<quality [^>]*\)/>.*#\1#p' "$samples")
with_quality "$tour" "$own_tour estimate=\"false\"/>" >"$out/tour-off.xml"
cp "$tour" "$out/tour-on.xml"
with_quality "$tour" '<quality target-psnr="40" interpolation="trilinear"/>' >"$out/tour-40.xml"
with_quality "$samples" "$own_samples estimate=\"false\"/>" >"$out/samples-off.xml"
cp "$samples" "$out/samples-on.xml"
with_quality "$samples" '<quality target-psnr="40" interpolation="trilinear"/>' >"$out/samples-40.xml"

cat >"$out/shadows-on.xml" <<'XML'
<job kind="video" name="shadows_orbit"><dataset source="gen:taylor-green" resolution="128" timesteps="1"/>
  <quality step="0.5"/><effects shading="phong"/><transfer curves="6" sigma="0.05"/>
  <scene><light type="scene" direction="0.3 -0.5 -1"/><shadows step="1"/></scene>
  <video width="512" height="512" fps="24" duration="0.5" bitrate="4M" codec="h264" container="mkv"/>
  <keyframe azimuth="30" zenith="65"><range index="2" alpha="0.15"/><range index="4" alpha="0.5"/><range index="5" alpha="0.9"/></keyframe>
  <keyframe azimuth="150" zenith="65"><range index="2" alpha="0.15"/><range index="4" alpha="0.5"/><range index="5" alpha="0.9"/></keyframe>
</job>
XML
with_quality "$out/shadows-on.xml" '<quality step="0.5" estimate="false"/>' >"$out/shadows-off.xml"

still() {  # name resolution width height timesteps azimuth
  cat >"$out/$1-on.xml" <<XML
<job kind="image" name="$1"><dataset source="gen:taylor-green" resolution="$2" timesteps="$5"/>
  <transfer curves="4" sigma="0.05"/><image width="$3" height="$4" format="png"/>
  <keyframe azimuth="$6" zenith="60"><range index="1" color="#2a6fdb" alpha="0.2"/><range index="3" color="#f2c14e" alpha="0.8"/></keyframe>
</job>
XML
  sed 's#<image #<quality estimate="false"/><image #' "$out/$1-on.xml" >"$out/$1-off.xml"
}
still still-256 256 512 512 2 30
still still-64 64 320 180 4 51

echo
echo "| run | CPU s (every rank) | wall s | render s (rank 0) | pilot s | estimated psnr | the statistics: the estimate's work |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
for s in still-256 still-64; do
  for i in $(seq "$rounds"); do
    run "$s off, round $i" "$out/$s-off.xml" "$out/$s.png"
    run "$s on, round $i" "$out/$s-on.xml" "$out/$s.png"
  done
done
for i in $(seq "$rounds"); do
  run "tour off, round $i" "$out/tour-off.xml" "$out/tour.mkv"
  run "tour on, round $i" "$out/tour-on.xml" "$out/tour.mkv"
done
run "tour target 40" "$out/tour-40.xml" "$out/tour.mkv"
for i in $(seq "$rounds"); do
  run "samples off, round $i" "$out/samples-off.xml" "$out/samples"
  run "samples on, round $i" "$out/samples-on.xml" "$out/samples"
done
run "samples target 40" "$out/samples-40.xml" "$out/samples"
for i in $(seq "$rounds"); do
  run "shadows off, round $i" "$out/shadows-off.xml" "$out/shadows.mkv"
  run "shadows on, round $i" "$out/shadows-on.xml" "$out/shadows.mkv"
done
echo
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg), $(date -u '+%H:%M UTC')"
