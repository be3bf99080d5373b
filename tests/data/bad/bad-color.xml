<!-- expect 5: must be a colour #rrggbb -->
<job kind="image">
  <dataset source="gen:marschner-lobb"/>
  <image width="64" height="64"/>
  <keyframe><range index="0" color="red"/></keyframe>
</job>
