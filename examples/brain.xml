<?xml version="1.0" encoding="UTF-8"?>
<!-- VolPack's brainsmall MRI head (Debian libvolpack1-dev), imported with
     farm-convert into examples/brain.vdb first: see examples/convert-and-render.md.
     The path is relative to this file's folder, so brain.vdb must sit beside it.
     For this scan, looking up from the south pole (zenith 180) at azimuth 270
     is an upright side view: face on the left, the cortex above. Curve 0 is
     left out on purpose (its tail reaches value 0, the background: see
     docs/job-format.md, "Curve 0 and the background").
     Render:  farm-render examples/brain.xml -o brain.png -->
<job kind="image" name="brain">
  <dataset source="vdb" path="brain.vdb" grid="density"/>
  <quality step="0.5" early-termination="0.998" interpolation="trilinear"/>
  <effects shading="phong"/>
  <transfer curves="6" sigma="0.04"/>
  <image width="512" height="512" format="png"/>
  <keyframe azimuth="270" zenith="180" zoom="1.6">
    <range index="1" color="#e8c8a8" alpha="0.3"/>
    <range index="2" color="#e07040" alpha="0.5"/>
    <range index="3" color="#fff0c0" alpha="0.9"/>
  </keyframe>
</job>
