#!/usr/bin/env bash
# Shading's gradient options on images and time (docs/rendering.md,
# "Gradients"): central differences (six more samples per shaded sample),
# the precomputed gradient channel, and the trilinear cell's slopes, on the
# real scans Debian ships (the ITK T1 head, VolPack's brainsmall) and on
# Marschner-Lobb 256^3, through farm-render jobs as a user runs them.
#   bench/bench_gradients.sh [BUILD_DIR] [OUT_DIR]
# Per scene and option: the render time of a 12-frame 512x512 orbit from the
# statistics and the job's CPU time (user + system: what a loaded machine
# disturbs least), each x the same job unshaded (the plain job), and the
# PSNR of a still's 8-bit RGB against the central-difference
# still (the still frames are left in OUT_DIR to look at). Single-threaded
# runs pinned to one core (taskset), the options alternating, the fastest of ROUNDS rounds.
#   SCENES="ml t1 br" (Marschner-Lobb, T1, brainsmall), ROUNDS=3, CORE=0 and
#   OPTIONS="central-differences precomputed trilinear" choose the sitting.
#   AGAINST=OTHER/farm-render adds rows of another build (before and after in
#   one sitting): its AGAINST_OPTIONS (default "precomputed") in the same rounds.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/.." && pwd)
build=${1:-$repo/build/release}
out=${2:-$PWD/gradient-options}
farm=$build/worker/farm-render convert=$build/tools/farm-convert
[ -x "$farm" ] && [ -x "$convert" ] || { echo "bench_gradients: build first ($farm, $convert)" >&2; exit 2; }
mkdir -p "$out"
t1=/usr/share/doc/insighttoolkit5-examples/examples/Data/KmeansTest_T1UCharRaw.nii.gz
brain=/usr/share/doc/libvolpack1-dev/examples/brainsmall.den
[ -f "$out/t1.vdb" ] || "$convert" "$t1" -o "$out/t1.vdb" --grid t1 >/dev/null
[ -f "$out/brain.vdb" ] || "$convert" "$brain" -o "$out/brain.vdb" --dims 128,128,84 --type uint8 --header-bytes 62 \
  --spacing 1,1,1.5 --threshold 10 >/dev/null

# job NAME KIND DATASET GRADIENT(none: unshaded) KEYFRAME
job() {
  local effects='<effects shading="phong" gradient="'$4'"/>'
  [ "$4" = none ] && effects=''
  local body='<image width="512" height="512" format="raw"/>' frames=$5
  [ "$2" = video ] && body='<video width="512" height="512" fps="24" duration="0.5" bitrate="4M" codec="h264" container="mkv"/>'
  cat > "$out/$1.xml" <<XML
<job kind="$2" name="$1">$3
  <quality step="0.5" early-termination="0.998" interpolation="trilinear"/>$effects
  <transfer curves="6" sigma="0.04"/>
  $body
  $frames
</job>
XML
}
ml='<dataset source="gen:marschner-lobb" resolution="256"/>'
t1d='<dataset source="vdb" path="t1.vdb" grid="t1"/>'
brd='<dataset source="vdb" path="brain.vdb" grid="density"/>'
kml='<keyframe azimuth="30" zenith="60" zoom="1.1"><range index="2" color="#3a7bd5" alpha="0.15"/><range index="3" color="#f4a261" alpha="0.9"/></keyframe>'
kt1='<keyframe azimuth="20" zenith="60" zoom="1.4"><range index="1" color="#c89070" alpha="0.015"/><range index="2" color="#d8a070" alpha="0.05"/><range index="3" color="#f0d090" alpha="0.5"/><range index="4" color="#fff4d0" alpha="0.9"/></keyframe>'
kbr='<keyframe azimuth="270" zenith="180" zoom="1.6"><range index="1" color="#e8c8a8" alpha="0.3"/><range index="2" color="#e07040" alpha="0.5"/><range index="3" color="#fff0c0" alpha="0.9"/></keyframe>'
# A 12-frame orbit: the keyframe and the same a third of a turn on.
orbit() {
  local a
  a=$(echo "$1" | sed -n 's/.*azimuth="\([0-9]*\)".*/\1/p')
  echo "$1${1/azimuth=\"$a\"/azimuth=\"$(((a + 120) % 360))\"}"
}

options=${OPTIONS:-central-differences precomputed trilinear}
against=${AGAINST:-} againstOptions=${AGAINST_OPTIONS:-precomputed}
[ -z "$against" ] || [ -x "$against" ] || { echo "bench_gradients: AGAINST=$against is not a program" >&2; exit 2; }
# An option's program: "g" this build's, "g@against" the other's.
farmOf() { case $1 in *@against) echo "$against";; *) echo "$farm";; esac; }
all=$options
[ -z "$against" ] || for g in $againstOptions; do all="$all $g@against"; done
echo "load average at the start: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
rows=()
scenes=${SCENES:-ml t1 br} rounds=${ROUNDS:-3} core=${CORE:-0}
for scene in $scenes; do
  case $scene in ml) d=$ml k=$kml;; t1) d=$t1d k=$kt1;; br) d=$brd k=$kbr;; esac
  # The still every PSNR is measured against.
  job "${scene}_central-differences" image "$d" central-differences "$k"
  "$farm" "$out/${scene}_central-differences.xml" -o "$out/${scene}_central-differences.raw" >/dev/null 2>&1
  for g in none $all; do
    job "${scene}_$g" image "$d" "${g%@against}" "$k"
    "$(farmOf "$g")" "$out/${scene}_$g.xml" -o "$out/${scene}_$g.raw" >/dev/null 2>&1
    job "${scene}_${g}_orbit" video "$d" "${g%@against}" "$(orbit "$k")"
  done
  # The orbit renders, alternating between the options, ROUNDS rounds; the fastest of each.
  for round in $(seq "$rounds"); do
    for g in none $all; do
      log=$(/usr/bin/time -f "cpu %U %S" taskset -c "$core" "$(farmOf "$g")" "$out/${scene}_${g}_orbit.xml" -o "$out/orbit.mkv" --threads 1 2>&1) ||
        { echo "bench_gradients: ${scene}_${g}_orbit.xml failed: $log" >&2; exit 1; }
      rows+=("$scene $g $(echo "$log" | awk '$1 == "render" && $3 == "s" { r = $2 } $1 == "cpu" { c = $2 + $3 } END { print r, c }')")
    done
  done
done
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
python3 - "$out" "$scenes" "$(printf '%s\n' "${rows[@]}")" "$all" <<'PY'
import math, sys
from array import array
out, scenes, rows = sys.argv[1], sys.argv[2].split(), [r.split() for r in sys.argv[3].splitlines()]
options = sys.argv[4].split()
def rgb8(path):  # premultiplied RGB over black, 8 bits, as an image file holds it
    with open(path, "rb") as f:
        f.readline()
        a = array("f")
        a.frombytes(f.read())
    return [min(255, max(0, math.floor(v * 255 + 0.5))) for i, v in enumerate(a) if i % 4 != 3]
def psnr(a, b):
    mse = sum((x - y) ** 2 for x, y in zip(a, b)) / len(a)
    return float("inf") if mse == 0 else 10 * math.log10(255 ** 2 / mse)
best, cpu = {}, {}
for scene, g, s, c in rows:
    best[(scene, g)] = min(best.get((scene, g), 1e9), float(s))
    cpu[(scene, g)] = min(cpu.get((scene, g), 1e9), float(c))
names = {"ml": "Marschner-Lobb 256^3", "t1": "T1 head (ITK)", "br": "brainsmall (VolPack)"}
print("| scene | gradient (@against: the other build) | render s (12 frames, 1 thread) | x plain | job CPU s | x plain | PSNR dB against central differences |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for scene in scenes:
    ref = rgb8(f"{out}/{scene}_central-differences.raw")
    plain = best[(scene, "none")]
    cplain = cpu[(scene, "none")]
    print(f"| {names[scene]} | none (plain) | {plain:.3f} | 1.00 | {cplain:.2f} | 1.00 | - |")
    for g in options:
        p = psnr(rgb8(f"{out}/{scene}_{g}.raw"), ref)
        print(f"| {names[scene]} | {g} | {best[(scene, g)]:.3f} | {best[(scene, g)] / plain:.2f} | "
              f"{cpu[(scene, g)]:.2f} | {cpu[(scene, g)] / cplain:.2f} | "
              f"{'identical' if p == float('inf') else '%.1f' % p} |")
PY
