<!-- expect 6: clip-plane removes all that is left of the volume -->
<job kind="image">
  <dataset source="gen:sphere-shells" resolution="32"/>
  <scene>
    <clip-plane origin="0.5 0.5 0.5" normal="1 0 0" coordinates="unit"/>
    <clip-plane origin="0.25 0 0" normal="-1 0 0" coordinates="unit"/>
  </scene>
  <image width="64" height="64"/>
  <keyframe/>
</job>
