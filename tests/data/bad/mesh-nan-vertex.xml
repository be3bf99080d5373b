<!-- expect 5: nan-vertex.obj:2: vertex coordinate 'nan' is not a finite number -->
<job kind="image">
  <dataset source="gen:marschner-lobb" resolution="32"/>
  <scene>
    <mesh path="../meshes/bad/nan-vertex.obj"/>
  </scene>
  <image width="64" height="64"/>
  <keyframe/>
</job>
