<!-- expect 4: must be even -->
<job kind="video">
  <dataset source="gen:taylor-green" timesteps="2"/>
  <video width="641" height="360" fps="25" duration="2"/>
  <keyframe/>
</job>
