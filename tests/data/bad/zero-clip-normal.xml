<!-- expect 5: clip-plane normal="0 0 0" has no direction -->
<job kind="image">
  <dataset source="gen:marschner-lobb" resolution="32"/>
  <scene>
    <clip-plane origin="16 16 16" normal="0 0 0"/>
  </scene>
  <image width="64" height="64"/>
  <keyframe/>
</job>
