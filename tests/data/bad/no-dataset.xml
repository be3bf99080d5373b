<!-- expect 2: needs a <dataset> -->
<job kind="image">
  <image width="64" height="64"/>
  <keyframe/>
</job>
