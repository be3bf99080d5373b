<!-- expect 6: time-label format="t = {tme}": unknown placeholder {tme} -->
<job kind="video">
  <dataset source="gen:taylor-green" resolution="16" timesteps="3"/>
  <video width="64" height="64" duration="1"/>
  <overlays>
    <time-label format="t = {tme}"/>
  </overlays>
  <keyframe time="0"/>
  <keyframe time="2"/>
</job>
