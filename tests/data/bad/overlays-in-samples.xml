<!-- expect 5: <overlays> do not apply to kind="samples" jobs -->
<job kind="samples">
  <dataset source="gen:taylor-green" resolution="16" timesteps="1"/>
  <samples zenith-steps="1" azimuth-steps="2" width="16" height="16"/>
  <overlays>
    <title>Strips are data</title>
  </overlays>
</job>
