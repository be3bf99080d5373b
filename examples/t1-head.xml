<?xml version="1.0" encoding="UTF-8"?>
<!-- The ITK T1-weighted head (Debian insighttoolkit5-examples,
     KmeansTest_T1UCharRaw.nii.gz: 128x128x62 voxels of 2x2x3 mm), imported
     with farm-convert into examples/t1.vdb (grid "t1") first: see
     examples/convert-and-render.md. The spacing is kept, so the head renders
     with its true proportions. The skin and the bright scalp fat of a T1 scan
     enclose the brain: this is a surface view of the head.
     Render:  farm-render examples/t1-head.xml -o t1-head.png -->
<job kind="image" name="t1-head">
  <dataset source="vdb" path="t1.vdb" grid="t1"/>
  <quality step="0.5" early-termination="0.998" interpolation="trilinear"/>
  <effects shading="phong"/>
  <transfer curves="6" sigma="0.04"/>
  <image width="512" height="512" format="png"/>
  <keyframe azimuth="20" zenith="60" zoom="1.4">
    <range index="1" color="#c89070" alpha="0.015"/>
    <range index="2" color="#d8a070" alpha="0.05"/>
    <range index="3" color="#f0d090" alpha="0.5"/>
    <range index="4" color="#fff4d0" alpha="0.9"/>
  </keyframe>
</job>
