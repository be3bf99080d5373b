<!-- expect 3: no such file -->
<job kind="image">
  <dataset source="vdb" path="does-not-exist.vdb"/>
  <image width="64" height="64"/>
  <keyframe/>
</job>
