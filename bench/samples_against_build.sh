#!/usr/bin/env bash
# The 6-curve samples job per view, this build against another one (issue 10:
# "the samples job per view, before and after"), run alternately in one sitting.
#   bench/samples_against_build.sh OLD/farm-render NEW/farm-render [RUNS] [OUT_DIR]
# Each dataset (128^3, one time step) as the thesis configuration: 5 x 18 views
# of 256x256, 6 curves (sigma 0.04), JPEG quality 60, one process. The time is
# farm-render's own "ms per view rendering" line (render only, no encode).
set -euo pipefail
old=$1 new=$2 runs=${3:-3} out=${4:-$(mktemp -d)}
mkdir -p "$out"
echo "load average at the start: $(cut -d' ' -f1-3 /proc/loadavg)"
per_view() {  # farm-render job -> ms per view
  rm -rf "$out/samples"
  "$1" "$2" -o "$out/samples" 2>&1 | sed -n 's/.*samples: \([0-9.]*\) ms per view rendering.*/\1/p'
}
printf '%-15s %5s %14s %14s %8s\n' dataset run "before ms/view" "after ms/view" ratio
for ds in marschner-lobb taylor-green sphere-shells; do
  cat > "$out/job.xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<job kind="samples" name="$ds">
  <dataset source="gen:$ds" resolution="128"/>
  <quality step="0.5" early-termination="0.998" interpolation="trilinear"/>
  <transfer curves="6" sigma="0.04"/>
  <samples zenith-steps="5" azimuth-steps="18" width="256" height="256" jpeg-quality="60" timesteps="all"/>
</job>
XML
  for i in $(seq "$runs"); do
    a=$(per_view "$old" "$out/job.xml")
    b=$(per_view "$new" "$out/job.xml")
    printf '%-15s %5d %14s %14s %7.2fx\n' "$ds" "$i" "$a" "$b" "$(python3 -c "print($a / $b)")"
  done
done
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
