<?xml version="1.0" encoding="UTF-8"?>
<!-- A fuzz seed that uses every element and most attributes of docs/job-format.md. -->
<job kind="video" name="everything">
  <dataset source="vdb" path="data/step_*.vdb;extra/t0010.vdb" grid="density" timesteps="3"/>
  <quality step="0.25" early-termination="0.99" interpolation="nearest"/>
  <effects shading="phong" time-blend="true"/>
  <transfer type="piecewise" curves="4" sigma="0.05">
    <point value="0" color="#000000" alpha="0"/>
    <point value="0.5" color="#ff8000" alpha="0.3"/>
    <point value="1" color="#ffffff" alpha="1"/>
  </transfer>
  <compositing strategy="radix-k" radix-k="8" group-size="2" float16="true"/>
  <video width="320" height="180" fps="30" duration="2.5" bitrate="800k" codec="h264" container="mkv" background="#102030"/>
  <keyframe azimuth="350" zenith="10" zoom="1.5" time="0" hold="0.5" interpolation="spline">
    <range index="2" color="#ff8000" alpha="0.25"/>
    <annotation>Vortex sheets &amp; tubes</annotation>
  </keyframe>
  <repeat count="2">
    <keyframe azimuth="10" zenith="170" time="2" transition="1" interpolation="smooth"><range index="0"/></keyframe>
    <repeat count="2"><keyframe azimuth="180"/></repeat>
  </repeat>
</job>
