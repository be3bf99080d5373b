<job kind="samples" name="seed">
  <dataset source="gen:taylor-green" resolution="32" timesteps="4"/>
  <samples zenith-steps="3" azimuth-steps="8" width="64" height="48" jpeg-quality="70" timesteps="1-2" pole-aware="true" depth="true"/>
  <keyframe><range index="1" alpha="0.5"/></keyframe>
</job>
