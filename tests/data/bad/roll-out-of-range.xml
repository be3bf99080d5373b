<!-- expect 5: keyframe roll="270" is out of range [-180, 180] -->
<job kind="image">
  <dataset source="gen:marschner-lobb" resolution="32"/>
  <image width="64" height="64"/>
  <keyframe azimuth="0" zenith="40" roll="270"/>
</job>
