<!-- expect 4: timesteps="2-9" must be all -->
<job kind="samples">
  <dataset source="gen:taylor-green" timesteps="4"/>
  <samples timesteps="2-9"/>
</job>
