<?xml version="1.0" encoding="UTF-8"?>
<!-- A still of the Marschner-Lobb test signal (the classic filter test). -->
<job kind="image" name="marschner-lobb">
  <dataset source="gen:marschner-lobb" resolution="128"/>
  <quality step="0.5" early-termination="0.99" interpolation="trilinear"/>
  <effects shading="none"/>
  <transfer curves="6" sigma="0.04"/>
  <image width="512" height="512" format="png"/>
  <keyframe azimuth="30" zenith="60" zoom="1">
    <range index="1" color="#3060c0" alpha="0.05"/>
    <range index="3" color="#e0e0e0" alpha="0.3"/>
    <range index="5" color="#f0a030" alpha="0.8"/>
  </keyframe>
</job>
