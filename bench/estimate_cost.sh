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
# Jobs: examples/taylor-green-tour.xml (200 frames),
# examples/samples-taylor-green.xml (360 views) and a shadows orbit (12 frames
# 512x512 of Taylor-Green 128^3, phong, a scene light and shadows: the orbit of
# bench/bench_effect_jobs.sh), each on 2 ranks.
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
  /usr/bin/time -f 'TIME %U %S %e' mpirun --oversubscribe --quiet -np 2 "$build/worker/farm-render" "$job" -o "$output" \
    >"$log" 2>&1 || { echo "farm-render failed, see $log" >&2; tail -5 "$log" >&2; exit 1; }
  local cpu wall work estimated
  cpu=$(awk '/^TIME/ {printf "%.1f", $2 + $3}' "$log")
  wall=$(awk '/^TIME/ {printf "%.1f", $4}' "$log")
  work=$(sed -n 's/.*; its work \([^;]*\);.*/\1/p' "$log")
  estimated=$(sed -n 's/^estimated psnr \([0-9.]* dB\).*/\1/p' "$log")
  printf '| %s | %s | %s | %s | %s |\n' "$name" "$cpu" "$wall" "${estimated:-none}" "${work:-none}"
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

echo
echo "| run | CPU s (every rank) | wall s | estimated psnr | the statistics: the estimate's work |"
echo "| --- | --- | --- | --- | --- |"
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
