<!-- expect 7: range index="6" is out of range -->
<job kind="image">
  <dataset source="gen:marschner-lobb"/>
  <transfer curves="6"/>
  <image width="64" height="64"/>
  <keyframe>
    <range index="6" color="#ff0000" alpha="0.5"/>
  </keyframe>
</job>
