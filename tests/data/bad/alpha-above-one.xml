<!-- expect 6: alpha="1.5" is out of range -->
<job kind="image">
  <dataset source="gen:marschner-lobb"/>
  <image width="64" height="64"/>
  <keyframe>
    <range index="0" color="#ff0000" alpha="1.5"/>
  </keyframe>
</job>
