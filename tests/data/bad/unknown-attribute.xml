<!-- expect 4: unknown attribute 'stepsize' -->
<job kind="image">
  <dataset source="gen:marschner-lobb" resolution="32"/>
  <quality stepsize="0.5"/>
  <image width="64" height="64"/>
  <keyframe azimuth="0" zenith="90"/>
</job>
