<!-- expect 3: must be one of -->
<job kind="image">
  <dataset source="gen:mandelbulb"/>
  <image width="64" height="64"/>
  <keyframe/>
</job>
