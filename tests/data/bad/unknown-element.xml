<!-- expect 5: unknown element <camera> -->
<job kind="image">
  <dataset source="gen:marschner-lobb" resolution="32"/>
  <image width="64" height="64"/>
  <camera fov="30"/>
  <keyframe azimuth="0" zenith="90"/>
</job>
