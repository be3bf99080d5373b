<?xml version="1.0" encoding="UTF-8"?>
<!-- The Taylor-Green tour's first segment with overlays burned into every
     frame: the title, the physical time (0.5 time units per step), and the
     colour legend of each frame's transfer function, which changes with the
     keyframes. docs/effects.md shows what each overlay looks like. -->
<job kind="video" name="taylor-green-overlays">
  <dataset source="gen:taylor-green" resolution="64" timesteps="6"/>
  <quality step="0.75"/>
  <effects time-blend="true"/>
  <video width="640" height="360" fps="25" duration="3"/>
  <overlays size="0.04">
    <title>Taylor–Green vortex, vorticity magnitude</title>
    <time-label format="t = {time:.2f}  (step {step})" time-per-step="0.5" position="lower-left"/>
    <legend title="|ω|" position="upper-right" length="0.5"/>
  </overlays>
  <keyframe azimuth="20" zenith="70" zoom="1.1" time="0">
    <range index="2" color="#2a6fdb" alpha="0.08"/>
    <range index="4" color="#f2c14e" alpha="0.5"/>
    <range index="5" color="#e4572e" alpha="0.9"/>
  </keyframe>
  <keyframe azimuth="140" zenith="60" zoom="1.3" time="5" interpolation="smooth">
    <range index="1" color="#2a6fdb" alpha="0.05"/>
    <range index="3" color="#76b041" alpha="0.4"/>
    <range index="4" color="#f2c14e" alpha="0.8"/>
  </keyframe>
</job>
