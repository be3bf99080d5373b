<!-- expect 4: timesteps="1x" must be all -->
<job kind="samples">
  <dataset source="gen:taylor-green" timesteps="4"/>
  <samples timesteps="1x"/>
</job>
