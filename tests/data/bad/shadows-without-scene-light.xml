<!-- expect 5: shadows need <light type="scene" -->
<job kind="image">
  <dataset source="gen:marschner-lobb" resolution="32"/>
  <scene>
    <shadows step="1"/>
    <light type="headlight" ambient="0.3"/>
  </scene>
  <image width="64" height="64"/>
  <keyframe/>
</job>
