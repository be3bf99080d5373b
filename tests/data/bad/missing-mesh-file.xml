<!-- expect 5: mesh path: -->
<job kind="image">
  <dataset source="gen:marschner-lobb" resolution="32"/>
  <scene>
    <mesh path="no-such-mesh.obj"/>
  </scene>
  <image width="64" height="64"/>
  <keyframe/>
</job>
