<!-- expect 4: bitrate="lots" -->
<job kind="video">
  <dataset source="gen:marschner-lobb"/>
  <video width="64" height="64" bitrate="lots"/>
  <keyframe/>
</job>
