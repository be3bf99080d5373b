<!-- expect 6: isosurface value="2.5" is outside the dataset's value range [0, 2] -->
<job kind="image">
  <dataset source="gen:taylor-green" resolution="32" timesteps="2"/>
  <scene>
    <isosurface value="1"/>
    <isosurface value="2.5" color="#ff0000"/>
  </scene>
  <image width="64" height="64"/>
  <keyframe/>
</job>
