<!-- expect 5: unknown attribute 'iso' on <isosurface> (allowed: value, normalized, color, opacity) -->
<job kind="image">
  <dataset source="gen:marschner-lobb" resolution="32"/>
  <scene>
    <isosurface iso="0.5"/>
  </scene>
  <image width="64" height="64"/>
  <keyframe/>
</job>
