<?xml version="1.0"?>
<samples-manifest format="volfarm-samples" version="1" job="before-one-manifest">
  <dataset name="taylor-green" source="gen:taylor-green" path="" dims="12 12 12" spacing="1 1 1" value-min="0" value-max="2" timesteps="2" />
  <camera model="orbit" fov-degrees="30" zoom="1" />
  <image width="8" height="8" jpeg-quality="90" chroma-subsampling="4:4:4" color-transform="RGB" background="#000000" />
  <layout zenith-steps="2" azimuth-steps="3" pole-aware="true" views="4" pixels-per-timestep="256" full-layout-pixels="384" />
  <curves count="4" sigma="0.0599999987">
    <curve index="0" centre="0.200000003" group="0" channel="r" />
    <curve index="1" centre="0.400000006" group="0" channel="g" />
    <curve index="2" centre="0.600000024" group="0" channel="b" />
    <curve index="3" centre="0.800000012" group="1" channel="r" />
  </curves>
  <timesteps>
    <timestep index="0" />
    <timestep index="1" />
  </timesteps>
  <color-strips>
    <range index="0" color="#440154" alpha="0" />
    <range index="1" color="#2a6fdb" alpha="0.5" />
    <range index="2" color="#4ab670" alpha="0" />
    <range index="3" color="#e4572e" alpha="0.899999976" />
  </color-strips>
  <depth-layers threshold="0.5" format="png16-gray" />
  <ring index="0" zenith="45" strip-width="16" strip-height="8">
    <view index="0" azimuth="0" x="0" y="0" width="8" height="8" />
    <view index="1" azimuth="180" x="8" y="0" width="8" height="8" />
    <files timestep="0">
      <curve-group index="0" file="t0000_ring0_curves0-2.jpg" />
      <curve-group index="1" file="t0000_ring0_curves3-3.jpg" />
      <color file="t0000_ring0_color.jpg" />
      <depth curve="0" file="t0000_ring0_depth_curve0.png" />
      <depth curve="1" file="t0000_ring0_depth_curve1.png" />
      <depth curve="2" file="t0000_ring0_depth_curve2.png" />
      <depth curve="3" file="t0000_ring0_depth_curve3.png" />
    </files>
    <files timestep="1">
      <curve-group index="0" file="t0001_ring0_curves0-2.jpg" />
      <curve-group index="1" file="t0001_ring0_curves3-3.jpg" />
      <color file="t0001_ring0_color.jpg" />
      <depth curve="0" file="t0001_ring0_depth_curve0.png" />
      <depth curve="1" file="t0001_ring0_depth_curve1.png" />
      <depth curve="2" file="t0001_ring0_depth_curve2.png" />
      <depth curve="3" file="t0001_ring0_depth_curve3.png" />
    </files>
  </ring>
  <ring index="1" zenith="135" strip-width="16" strip-height="8">
    <view index="0" azimuth="0" x="0" y="0" width="8" height="8" />
    <view index="1" azimuth="180" x="8" y="0" width="8" height="8" />
    <files timestep="0">
      <curve-group index="0" file="t0000_ring1_curves0-2.jpg" />
      <curve-group index="1" file="t0000_ring1_curves3-3.jpg" />
      <color file="t0000_ring1_color.jpg" />
      <depth curve="0" file="t0000_ring1_depth_curve0.png" />
      <depth curve="1" file="t0000_ring1_depth_curve1.png" />
      <depth curve="2" file="t0000_ring1_depth_curve2.png" />
      <depth curve="3" file="t0000_ring1_depth_curve3.png" />
    </files>
    <files timestep="1">
      <curve-group index="0" file="t0001_ring1_curves0-2.jpg" />
      <curve-group index="1" file="t0001_ring1_curves3-3.jpg" />
      <color file="t0001_ring1_color.jpg" />
      <depth curve="0" file="t0001_ring1_depth_curve0.png" />
      <depth curve="1" file="t0001_ring1_depth_curve1.png" />
      <depth curve="2" file="t0001_ring1_depth_curve2.png" />
      <depth curve="3" file="t0001_ring1_depth_curve3.png" />
    </files>
  </ring>
</samples-manifest>
