<?xml version="1.0" encoding="UTF-8"?>
<!-- A still of the Marschner-Lobb test signal (the classic reconstruction
     filter test): two narrow subranges around its 0.5 isovalue, where the
     rings are, with headlight shading. -->
<job kind="image" name="marschner-lobb">
  <dataset source="gen:marschner-lobb" resolution="128"/>
  <quality step="0.5" early-termination="0.998" interpolation="trilinear"/>
  <effects shading="phong"/>
  <transfer curves="6" sigma="0.025"/>
  <image width="512" height="512" format="png"/>
  <keyframe azimuth="30" zenith="50" zoom="1.1">
    <range index="2" color="#3a7bd5" alpha="0.15"/>
    <range index="3" color="#f4a261" alpha="0.9"/>
  </keyframe>
</job>
