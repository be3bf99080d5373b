<!-- expect 4: step="-1" is out of range -->
<job kind="image">
  <dataset source="gen:marschner-lobb"/>
  <quality step="-1"/>
  <image width="64" height="64"/>
  <keyframe/>
</job>
