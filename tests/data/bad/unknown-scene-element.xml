<!-- expect 5: unknown element <slice> in <scene> (allowed: isosurface, mesh, outline, light, shadows, clip-plane, cut-away) -->
<job kind="image">
  <dataset source="gen:marschner-lobb" resolution="32"/>
  <scene>
    <slice normal="0 0 1"/>
  </scene>
  <image width="64" height="64"/>
  <keyframe/>
</job>
