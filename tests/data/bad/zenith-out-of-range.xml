<!-- expect 6: zenith="190" is out of range -->
<job kind="image">
  <dataset source="gen:marschner-lobb" resolution="32"/>
  <image width="64" height="64"/>

  <keyframe azimuth="0" zenith="190"/>
</job>
