<!-- expect 3: step="fast" is not a number -->
<job kind="image">
  <quality step="fast"/>
  <dataset source="gen:marschner-lobb"/>
  <image width="64" height="64"/>
  <keyframe/>
</job>
