#!/usr/bin/env bash
# A video's per-frame checks against the measured error (issue 23: "the choice
# is checked per frame ... as it renders"): farm-render renders frames of a
# video job as a lossless segment with the estimate on, and logs each checked
# frame's estimate; every checked frame is then rendered alone as the
# converged render of the same job (step 1/16, pre-integrated, no early
# termination, estimate off) and the two 8-bit RGB frames are compared: PSNR
# and the 99.9th percentile of a pixel's largest channel error, in levels
# (farm/accuracy/image_error.h's definition).
#   bench/video_checks.sh BUILD_DIR [JOB.xml] [FRAMES ...] [-- QUALITY]
# FRAMES: segments A-B of the job's timeline (default 0-47 152-199); QUALITY:
# a <quality .../> element to use instead of the job's (e.g. a target).
set -euo pipefail
build=$1
shift
src=$(cd "$(dirname "$0")/.." && pwd)
job=${1:-$src/examples/taylor-green-tour.xml}
[ $# -gt 0 ] && shift
segments=() quality=""
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then quality=$2; break; fi
  segments+=("$1")
  shift
done
[ ${#segments[@]} -gt 0 ] || segments=(0-47 152-199)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
render() { mpirun --oversubscribe --quiet -np 2 "$build/worker/farm-render" "$@" </dev/null; }  # mpirun reads stdin
echo "sitting: $(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg) at the start"
if [ -n "$quality" ]; then sed "s#<quality [^>]*/>#$quality#" "$job" >"$out/job.xml"; else cp "$job" "$out/job.xml"; fi
sed 's#<quality \([^>]*\)/>#<quality \1 estimate="false"/>#' "$out/job.xml" |
  sed 's#<quality [^>]*/>#<quality step="0.0625" classification="preintegrated" early-termination="1" interpolation="trilinear" estimate="false"/>#' \
    >"$out/converged.xml"
echo "job: $job, quality: $(grep -o '<quality [^>]*/>' "$out/job.xml")"
echo
echo "| frame | setting (after the check) | estimated psnr dB | measured psnr dB | estimate - measured dB | p99.9 est | p99.9 measured |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
for seg in "${segments[@]}"; do
  first=${seg%-*}
  render "$out/job.xml" --frames "$seg" --segment lossless --log-level debug -o "$out/seg.mkv" >"$out/seg.log" 2>&1 ||
    { tail -5 "$out/seg.log" >&2; exit 1; }
  sed -n 's/.*frame \([0-9]*\): estimated psnr \([0-9.inf]*\) dB, p99.9 \([0-9.]*\) levels (\(.*\))$/\1 \2 \3 \4/p' "$out/seg.log" |
    sort -n | while read -r frame est p999 setting; do
      render "$out/converged.xml" --frames "$frame-$frame" --segment lossless -o "$out/ref.mkv" >"$out/ref.log" 2>&1 ||
        { tail -5 "$out/ref.log" >&2; exit 1; }
      k=$((frame - first))
      ffmpeg -nostdin -v error -y -i "$out/seg.mkv" -vf "select=eq(n\,$k)" -frames:v 1 -f rawvideo -pix_fmt rgb24 "$out/a.rgb"
      ffmpeg -nostdin -v error -y -i "$out/ref.mkv" -frames:v 1 -f rawvideo -pix_fmt rgb24 "$out/b.rgb"
      python3 - "$out/a.rgb" "$out/b.rgb" "$frame" "$est" "$p999" "$setting" <<'PY'
import math, sys
a, b = open(sys.argv[1], "rb").read(), open(sys.argv[2], "rb").read()
assert len(a) == len(b) and len(a) % 3 == 0, (len(a), len(b))
se = sum((x - y) * (x - y) for x, y in zip(a, b))
mse = se / len(a)
psnr = float("inf") if mse == 0 else 10 * math.log10(255 * 255 / mse)
worst = sorted(max(abs(a[i] - b[i]), abs(a[i + 1] - b[i + 1]), abs(a[i + 2] - b[i + 2])) for i in range(0, len(a), 3))
p999 = worst[min(len(worst) - 1, int(math.ceil(0.999 * len(worst))) - 1)]
frame, est, est_p, setting = sys.argv[3], float(sys.argv[4]), sys.argv[5], sys.argv[6]
print(f"| {frame} | {setting} | {est:.1f} | {psnr:.1f} | {est - psnr:+.1f} | {est_p} | {p999} |")
PY
    done
done
echo
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg), $(date -u '+%H:%M UTC')"
