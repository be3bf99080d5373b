<!-- expect 3: unexpected text inside <quality> -->
<job kind="image">
  <quality step="0.5">fast please</quality>
  <dataset source="gen:marschner-lobb"/>
  <image width="64" height="64"/>
  <keyframe/>
</job>
