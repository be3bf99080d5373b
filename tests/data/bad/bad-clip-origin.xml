<!-- expect 5: clip-plane origin="1 2" must be three numbers "x y z" -->
<job kind="image">
  <dataset source="gen:marschner-lobb" resolution="32"/>
  <scene>
    <clip-plane origin="1 2" normal="1 0 0"/>
  </scene>
  <image width="64" height="64"/>
  <keyframe/>
</job>
