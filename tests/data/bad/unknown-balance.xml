<!-- expect 5: balance="dynamic" -->
<job kind="image">
  <dataset source="gen:marschner-lobb"/>
  <image width="64" height="64"/>
  <compositing balance="dynamic"/>
  <keyframe/>
</job>
