<?xml version="1.0" encoding="UTF-8"?>
<!-- The orbit that issue 10 measures the renderer by: Marschner-Lobb 256^3
     into 512x512 at step 0.5 voxel, 36 frames, H.264. Run it with one process
     and time the whole run (docs/benchmarks.md, "SIMD packets"):
       time farm-render examples/marschner-lobb-orbit.xml -o orbit.mkv
     farm-render with its marcher option set to scalar renders it with the scalar reference. -->
<job kind="video" name="marschner-lobb-orbit">
  <dataset source="gen:marschner-lobb" resolution="256"/>
  <quality step="0.5" early-termination="0.998" interpolation="trilinear"/>
  <effects shading="phong"/>
  <transfer curves="6" sigma="0.025"/>
  <video width="512" height="512" fps="24" duration="1.5" bitrate="4M" codec="h264" container="mkv"/>
  <keyframe azimuth="0" zenith="60" zoom="1.1">
    <range index="2" color="#3a7bd5" alpha="0.15"/>
    <range index="3" color="#f4a261" alpha="0.9"/>
  </keyframe>
  <keyframe azimuth="120" zenith="60" zoom="1.1">
    <range index="2" color="#3a7bd5" alpha="0.15"/>
    <range index="3" color="#f4a261" alpha="0.9"/>
  </keyframe>
  <keyframe azimuth="240" zenith="60" zoom="1.1">
    <range index="2" color="#3a7bd5" alpha="0.15"/>
    <range index="3" color="#f4a261" alpha="0.9"/>
  </keyframe>
  <keyframe azimuth="350" zenith="60" zoom="1.1">
    <range index="2" color="#3a7bd5" alpha="0.15"/>
    <range index="3" color="#f4a261" alpha="0.9"/>
  </keyframe>
</job>
