<!-- expect 4: unexpected element <file> inside <dataset> -->
<job kind="image">
  <dataset source="gen:marschner-lobb">
    <file name="x.vdb"/>
  </dataset>
  <image width="64" height="64"/>
  <keyframe/>
</job>
