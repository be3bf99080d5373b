<?xml version="1.0" encoding="UTF-8"?>
<!-- A tour of the decaying Taylor-Green vortex: orbit, a pause, a look from
     above, then over the pole, while time runs through the steps and the
     visible subranges change. The README's first command renders it. -->
<job kind="video" name="taylor-green-tour">
  <dataset source="gen:taylor-green" resolution="96" timesteps="6"/>
  <quality step="0.75" early-termination="0.998" interpolation="trilinear"/>
  <effects shading="none" time-blend="true"/>
  <transfer curves="6" sigma="0.04"/>
  <video width="640" height="360" fps="25" duration="8" bitrate="4M" codec="h264" container="mkv"/>
  <keyframe azimuth="20" zenith="70" zoom="1.1" time="0" hold="0.5">
    <range index="2" color="#2a6fdb" alpha="0.08"/>
    <range index="4" color="#f2c14e" alpha="0.5"/>
    <range index="5" color="#e4572e" alpha="0.9"/>
    <annotation>Taylor-Green vortex: vorticity magnitude at t = 0</annotation>
  </keyframe>
  <keyframe azimuth="140" zenith="60" zoom="1.3" time="2" interpolation="smooth">
    <range index="1" color="#2a6fdb" alpha="0.05"/>
    <range index="3" color="#76b041" alpha="0.4"/>
    <range index="4" color="#f2c14e" alpha="0.8"/>
    <annotation>The vortex tubes decay: lower subranges take over</annotation>
  </keyframe>
  <keyframe azimuth="250" zenith="20" zoom="1.2" time="4" interpolation="spline">
    <range index="0" color="#17becf" alpha="0.03"/>
    <range index="2" color="#76b041" alpha="0.5"/>
    <range index="3" color="#f2c14e" alpha="0.9"/>
    <annotation>From above</annotation>
  </keyframe>
  <keyframe azimuth="20" zenith="80" zoom="1" time="5">
    <range index="1" color="#2a6fdb" alpha="0.3"/>
    <range index="2" color="#e4572e" alpha="0.9"/>
  </keyframe>
</job>
