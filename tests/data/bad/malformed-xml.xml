<!-- expect 6: not well formed -->
<job kind="image">
  <dataset source="gen:marschner-lobb"/>
  <image width="64" height="64"/>
  <keyframe azimuth="0" zenith="90">
</job>
