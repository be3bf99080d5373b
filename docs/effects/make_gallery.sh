#!/bin/bash
# One frame per effect (docs/effects.md, "Frames"), Taylor-Green 128^3, 400x400,
# written into the current folder: mkdir -p /tmp/g && cd /tmp/g && bash REPO/docs/effects/make_gallery.sh
set -e
REPO=${REPO:-$(cd "$(dirname "$0")/../.." && pwd)}
BIN=${BIN:-$REPO/build/release/worker/farm-render}
MESH=$REPO/tests/data/meshes/cube.obj
LIGHT='<light type="scene" direction="0.4 -0.6 -1"/>'
job() { # name effects scene overlays
cat > $1.xml <<XML
<job kind="image" name="$1">
  <dataset source="gen:taylor-green" resolution="128" timesteps="1"/>
  <quality step="0.5"/>
  <transfer curves="6" sigma="0.05"/>
  $2
  <scene>$3</scene>
  <overlays>$4</overlays>
  <image width="400" height="400" background="#101418"/>
  <keyframe azimuth="35" zenith="60" zoom="1.0">
${RANGES:-<range index="2" color="#2a6fdb" alpha="0.08"/><range index="4" color="#f2c14e" alpha="0.35"/><range index="5" color="#e4572e" alpha="0.8"/>}
  </keyframe>
</job>
XML
$BIN $1.xml -o $1.png 2>&1 | grep -iE "warn|error" || true
}
[ -n "$ONLY" ] && { eval "$ONLY"; exit; }
job plain "" "" ""
job phong '<effects shading="phong"/>' "" ""
job scene_light '<effects shading="phong"/>' "$LIGHT" ""
job shadows '<effects shading="phong"/>' "$LIGHT<shadows step=\"1\"/>" ""
RANGES='<range index="5" color="#e4572e" alpha="0.5"/>' job isosurface '<effects shading="phong"/>' '<isosurface value="0.35" normalized="true" color="#8ab4f8" opacity="0.35"/><isosurface value="0.6" normalized="true" color="#f08c33"/>' ""
job mesh_outline '' "<mesh path=\"$MESH\" coordinates=\"unit\" opacity=\"0.35\" color=\"#9ad17b\"/><outline/>" ""
job clip_plane '<effects shading="phong"/>' '<clip-plane origin="0.5 0.5 0.5" normal="1 0.3 0" coordinates="unit"/><outline/>' ""
RANGES='<range index="5" color="#e4572e" alpha="0.6"/>' job cut_away '<effects shading="phong"/>' '<cut-away min="0.45 -0.2 0.45" max="1.2 0.55 1.2" coordinates="unit"/><isosurface value="0.35" normalized="true" color="#8ab4f8"/><outline/>' ""
job overlays '' '' '<title>Taylor–Green vortex</title><time-label format="t = {time:.2f} s" time-per-step="0.1"/><legend/>'
# The sheet in docs/effects/gallery.jpg, in the order of docs/effects.md.
ffmpeg -loglevel error -y -i plain.png -i phong.png -i scene_light.png -i shadows.png -i isosurface.png \
  -i mesh_outline.png -i clip_plane.png -i cut_away.png -i overlays.png \
  -filter_complex "xstack=inputs=9:layout=0_0|w0_0|w0+w1_0|0_h0|w0_h0|w0+w1_h0|0_h0+h3|w0_h0+h3|w0+w1_h0+h3" \
  -q:v 3 gallery.jpg
