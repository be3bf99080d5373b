<!-- expect 5: cut-away removes all of the volume that the clip planes leave -->
<job kind="image">
  <dataset source="gen:sphere-shells" resolution="32"/>
  <scene>
    <cut-away min="-20 -20 -20" max="20 20 20" coordinates="world"/>
  </scene>
  <image width="64" height="64"/>
  <keyframe/>
</job>
