#!/usr/bin/env bash
# volfarm against ParaView 5.11 (Debian) on issue 10's scene: Marschner-Lobb
# 256^3 into 512x512, the transfer function and camera of
# examples/marschner-lobb-orbit.xml, no shading (ParaView's default) unless SHADING says.
#   [SHADING="off on cd"] [ORBIT_ONLY=1] bench/peer/compare_paraview.sh [BUILD_DIR] [OUT_DIR] [RUNS]
# Prints two tables (docs/benchmarks.md, "Against ParaView"):
#  1. one view per step, unshaded: seconds per frame and PSNR of 8-bit RGB against the
#     renderer's own step-1/16 frame, for ParaView's OpenGL ray caster (on Mesa
#     llvmpipe: the CPU cores), VTK's CPU fixed-point ray caster and volfarm
#     (ORBIT_ONLY=1 skips it);
#  2. the whole 36-frame orbit into H.264 Matroska, wall time, RUNS runs each,
#     alternating (ParaView writes PNG frames; ffmpeg encodes them, as its users do).
#     SHADING lists the orbits of each run (default "off"): off = unshaded in both;
#     on = ParaView Shade=1 against the example as it is (Phong, the job file's
#     default gradient); cd = volfarm's Phong from central differences, against
#     the same run's ParaView Shade=1 (ParaView's gradient is central differences too).
# ParaView is a benchmark-only dependency (440 MB): installed here if missing,
# not by deploy/install-deps.sh.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=${1:-$repo/build/release}
out=${2:-$PWD/paraview-comparison}
runs=${3:-3}
shading=${SHADING:-off}
for v in $shading; do case $v in off|on|cd) ;; *) echo "compare_paraview: SHADING: '$v' is not off, on or cd" >&2; exit 2 ;; esac; done
farm=$build/worker/farm-render
[ -x "$farm" ] || { echo "compare_paraview: no $farm (build first)" >&2; exit 2; }
if ! command -v pvbatch >/dev/null || ! command -v xvfb-run >/dev/null || ! dpkg -s python3-paraview >/dev/null 2>&1; then
  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends paraview python3-paraview python3-numpy xvfb ffmpeg >/dev/null
fi
mkdir -p "$out"
rm -rf "${out:?}"/*
pv() { xvfb-run -a pvbatch "$here/paraview_ml.py" "$@" 2>/dev/null | tail -1; }

# A volfarm job of the orbit's view at azimuth 30: kind image (a PNG) or a
# 12-frame video of that still view (its render time / 12 is a frame's).
job() {  # kind step classification file
  local body
  if [ "$1" = image ]; then body='<image width="512" height="512" format="png"/>'
  else body='<video width="512" height="512" fps="24" duration="0.5" bitrate="4M" codec="h264" container="mkv"/>'; fi
  local k='<keyframe azimuth="30" zenith="60" zoom="1.1"><range index="2" color="#3a7bd5" alpha="0.15"/><range index="3" color="#f4a261" alpha="0.9"/></keyframe>'
  cat > "$4" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<job kind="$1" name="peer-$2">
  <dataset source="gen:marschner-lobb" resolution="256"/>
  <quality step="$2" early-termination="0.998" interpolation="trilinear" classification="$3"/>
  <transfer curves="6" sigma="0.025"/>
  $body
  $k
  $( [ "$1" = video ] && echo "$k" )
</job>
XML
}

echo "load average at the start: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
pv_gpu='[]' pv_cpu='[]' psnr_gpu='[]' psnr_cpu='[]' psnr_vf='[]'
concat_json() { python3 -c 'import json,sys; print(json.dumps(json.loads(sys.argv[1]) + json.loads(sys.argv[2])))' "$1" "$2"; }
vf_rows=()
pngs() { python3 -c 'import json,sys; print(" ".join(r["png"] for r in json.loads(sys.argv[1])))' "$1"; }
if [ "${ORBIT_ONLY:-0}" != 1 ]; then
echo "== 1. one frame per step (the renderers alternate step by step)" >&2
for step in 0.0625 0.5 0.75 1 1.5 2 3; do
  case $step in 0.0625|0.5|1|2)
    pv_gpu=$(concat_json "$pv_gpu" "$(pv frames --out "$out/pv" --mapper gpu --steps "$step" --repeats 7)")
    pv_cpu=$(concat_json "$pv_cpu" "$(pv frames --out "$out/pv" --mapper cpu --steps "$step" --repeats 7)") ;;
  esac
  for cls in point preintegrated; do
    [ "$cls" = preintegrated ] && [ "$step" = 0.0625 ] && continue
    job image "$step" "$cls" "$out/still.xml"
    "$farm" "$out/still.xml" -o "$out/vf_${cls}_step_$step.png" >/dev/null 2>&1
    job video "$step" "$cls" "$out/twelve.xml"
    # the fastest of 3 runs of 12 frames (the machine is noisy; ParaView's figure is its fastest too)
    r=$(for i in 1 2 3; do "$farm" "$out/twelve.xml" -o "$out/twelve.mkv" 2>&1 | awk '$1 == "render" && $3 == "s" { print $2 }'; done | sort -g | head -1)
    vf_rows+=("$cls $step $r $out/vf_${cls}_step_$step.png")
  done
done
psnr_gpu=$(pv psnr --out "$out" --images $(pngs "$pv_gpu"))
psnr_cpu=$(pv psnr --out "$out" --images $(pngs "$pv_cpu"))
psnr_vf=$(pv psnr --out "$out" --images "$out/vf_point_step_0.0625.png" $(printf '%s\n' "${vf_rows[@]}" | awk '$2 != "0.0625" { print $4 }'))
fi

echo "== 2. the 36-frame orbit ($shading), $runs runs each, alternating" >&2
grep -q '<effects shading="phong"/>' "$repo/examples/marschner-lobb-orbit.xml" ||
  { echo "compare_paraview: examples/marschner-lobb-orbit.xml no longer says <effects shading=\"phong\"/>" >&2; exit 2; }
sed 's#<effects shading="phong"/>##' "$repo/examples/marschner-lobb-orbit.xml" > "$out/orbit-off.xml"
cp "$repo/examples/marschner-lobb-orbit.xml" "$out/orbit-on.xml"
sed 's#<effects shading="phong"/>#<effects shading="phong" gradient="central-differences"/>#' \
  "$repo/examples/marschner-lobb-orbit.xml" > "$out/orbit-cd.xml"
# One line per orbit: shading, ParaView's seconds (- for cd: the run's Shade=1
# figure), volfarm's wall seconds, volfarm's render seconds (its statistics).
orbit_rows=()
# CPU seconds (user + system) of a command and its children, into a file.
cpu() { local f=$1; shift; /usr/bin/time -f '%U %S' -o "$f" "$@"; }
for i in $(seq "$runs"); do
  for v in $shading; do
    pvs=- pvcpu=-
    if [ "$v" != cd ]; then
      t0=$(date +%s.%N)
      rm -rf "$out/orbit_frames"
      cpu "$out/pv.cpu" xvfb-run -a pvbatch "$here/paraview_ml.py" orbit --out "$out/orbit_frames" --mapper gpu \
        $([ "$v" = on ] && echo --shade) >/dev/null 2>&1
      cpu "$out/ffmpeg.cpu" ffmpeg -loglevel error -y -framerate 24 -i "$out/orbit_frames/frame_%03d.png" -c:v libx264 -b:v 4M -pix_fmt yuv420p "$out/paraview-orbit-$v.mkv"
      pvs=$(python3 -c "import sys; print(float(sys.argv[2]) - float(sys.argv[1]))" "$t0" "$(date +%s.%N)")
      pvcpu=$(cat "$out/pv.cpu" "$out/ffmpeg.cpu" | awk '{ s += $1 + $2 } END { print s }')
    fi
    t1=$(date +%s.%N)
    cpu "$out/vf.cpu" "$farm" "$out/orbit-$v.xml" -o "$out/volfarm-orbit-$v.mkv" > "$out/volfarm-orbit-$v.log" 2>&1
    t2=$(date +%s.%N)
    render=$(awk '$1 == "render" && $3 == "s" { print $2 }' "$out/volfarm-orbit-$v.log" | head -1)
    vfcpu=$(awk '{ print $1 + $2 }' "$out/vf.cpu")
    orbit_rows+=("$i $v $pvs $(python3 -c "import sys; print(float(sys.argv[2]) - float(sys.argv[1]))" "$t1" "$t2") ${render:--} $pvcpu $vfcpu")
    echo "  run $i $v: ParaView $pvs s ($pvcpu CPU s), volfarm ${orbit_rows[-1]} ; load $(cut -d' ' -f1-3 /proc/loadavg)" >&2
  done
done

echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
python3 - "$pv_gpu" "$pv_cpu" "$psnr_gpu" "$psnr_cpu" "$psnr_vf" "$(printf '%s\n' "${vf_rows[@]}")" "$(printf '%s\n' "${orbit_rows[@]}")" <<'PY'
import json, statistics, sys
pv_gpu, pv_cpu, ps_gpu, ps_cpu, ps_vf = (json.loads(a) for a in sys.argv[1:6])
vf = [l.split() for l in sys.argv[6].splitlines()]
orbit = [l.split() for l in sys.argv[7].splitlines()]
psnr = {r["png"]: r["psnr_db"] for r in ps_gpu + ps_cpu + ps_vf}
rows = []
for name, runs in (("ParaView OpenGL (llvmpipe)", pv_gpu), ("VTK CPU fixed-point", pv_cpu)):
    for r in runs:
        rows.append((name, "point", r["step"], r["s_per_frame"], psnr.get(r["png"])))
for cls, step, render, png in vf:
    rows.append(("volfarm", cls, float(step), float(render) / 12, psnr.get(png)))
print("Fastest of several for both: volfarm 12 frames of the view, render time / 12, fastest of 3 runs; ParaView the fastest of 7 renders + read-backs after a first")
print("One view (azimuth 30, zenith 60, zoom 1.1), 512x512; PSNR of 8-bit RGB against the renderer's own step-1/16 frame")
print("%-28s %-14s %6s %10s %9s" % ("renderer", "classification", "step", "s/frame", "PSNR dB"))
for n, c, s, t, p in rows:
    print("%-28s %-14s %6g %10.3f %9s" % (n, c, s, t, "ref" if p is None else "%.2f" % p))
print()
if not rows:
    print("(one view per step: skipped, ORBIT_ONLY=1)")
print("At equal error: for each ParaView row, volfarm's fastest row with PSNR at least as high")
for n, c, s, t, p in rows:
    if n == "volfarm" or p is None:
        continue
    better = [(t2, c2, s2, p2) for n2, c2, s2, t2, p2 in rows if n2 == "volfarm" and p2 is not None and p2 >= p]
    if better:
        t2, c2, s2, p2 = min(better)
        print("  %-28s step %-5g %.3f s at %.2f dB  ->  volfarm %s step %g %.3f s at %.2f dB: %.1fx" % (n, s, t, p, c2, s2, t2, p2, t / t2))
    else:
        print("  %-28s step %-5g %.3f s at %.2f dB  ->  no volfarm row as accurate" % (n, s, t, p))
print()
names = {"off": "unshaded", "on": "shaded (Phong; volfarm's job-file default gradient)",
         "cd": "shaded (Phong; volfarm's central differences)"}
print("The 36-frame orbit into H.264 Matroska, whole job, wall seconds per run (alternating within each run):")
pv_of = {(r, v): (float(p), float(pc)) for r, v, p, w, t, pc, vc in orbit if p != "-"}
ratios = {}
for r, v, p, w, t, pc, vc in orbit:
    pvs, pvc = pv_of.get((r, "on" if v == "cd" else v), (float("nan"), float("nan")))
    row = (pvs, float(w), pvs / float(w), pvc, float(vc), pvc / float(vc))
    ratios.setdefault(v, []).append(row)
    print("  run %s, %-52s ParaView pvbatch + ffmpeg %6.2f s (%6.2f CPU s)   volfarm farm-render %6.2f s (%6.2f CPU s, "
          "render %s s)   ratio %.2fx wall, %.2fx CPU" % (r, names[v] + ":", pvs, pvc, float(w), float(vc), t, row[2], row[5]))
for v, rs in ratios.items():
    med = [statistics.median(x[k] for x in rs) for k in (0, 1, 3, 4)]
    print("  median, %s: ParaView %.2f s (%.2f CPU s), volfarm %.2f s (%.2f CPU s): %.2fx wall, %.2fx CPU"
          % (names[v], med[0], med[2], med[1], med[3], med[0] / med[1], med[2] / med[3]))
PY
