<!-- expect 2: renders one <keyframe> -->
<job kind="image">
  <dataset source="gen:marschner-lobb"/>
  <image width="64" height="64"/>
  <keyframe azimuth="0"/>
  <keyframe azimuth="90"/>
</job>
