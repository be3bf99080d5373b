<!-- expect 5: <quality> given twice -->
<job kind="image">
  <dataset source="gen:marschner-lobb"/>
  <quality step="0.5"/>
  <quality step="1"/>
  <image width="64" height="64"/>
  <keyframe/>
</job>
