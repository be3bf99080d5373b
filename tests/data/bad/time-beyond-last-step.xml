<!-- expect 5: time="4" is out of range -->
<job kind="video">
  <dataset source="gen:taylor-green" timesteps="4"/>
  <video width="64" height="64" fps="10" duration="1"/>
  <keyframe time="4"/>
</job>
