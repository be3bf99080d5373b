<!-- expect 5: repeat holds no keyframe -->
<job kind="video">
  <dataset source="gen:marschner-lobb"/>
  <video width="64" height="64"/>
  <repeat count="2">
  </repeat>
</job>
