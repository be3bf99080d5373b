<?xml version="1.0" encoding="UTF-8"?>
<!-- Four nested spherical shells (values 0.25, 0.5, 0.75, 1 on background 0),
     Phong-shaded, with a piecewise-linear transfer function: one narrow tent
     per shell value, opaque for the innermost shell and ever more transparent
     outwards, so that every shell shows through the ones around it.
     The shells have sharp edges: trilinear interpolation across an edge passes
     through every value below the shell's own, so each tent also catches a
     thin film at the edges of the shells with higher values (the faint rims
     and the fine voxel-staircase pattern). Narrow tents keep those films thin.
     Point sampling aliases on tents this narrow (moire, wood grain at step
     0.5); pre-integrated classification at step 2 has the error of point
     sampling at step 0.5 in about half the time (docs/accuracy.md).
     Render:  farm-render examples/sphere-shells.xml -o shells.png -->
<job kind="image" name="sphere-shells">
  <dataset source="gen:sphere-shells" resolution="192"/>
  <quality step="2" early-termination="0.998" interpolation="trilinear" classification="preintegrated"/>
  <effects shading="phong"/>
  <transfer type="piecewise">
    <point value="0.21" color="#f2c14e" alpha="0"/>
    <point value="0.25" color="#f2c14e" alpha="0.6"/>
    <point value="0.29" color="#f2c14e" alpha="0"/>
    <point value="0.46" color="#e4572e" alpha="0"/>
    <point value="0.50" color="#e4572e" alpha="0.1"/>
    <point value="0.54" color="#e4572e" alpha="0"/>
    <point value="0.71" color="#76b041" alpha="0"/>
    <point value="0.75" color="#76b041" alpha="0.035"/>
    <point value="0.79" color="#76b041" alpha="0"/>
    <point value="0.96" color="#2a6fdb" alpha="0"/>
    <point value="1.00" color="#2a6fdb" alpha="0.015"/>
  </transfer>
  <image width="512" height="512" format="png"/>
  <!-- With a piecewise transfer function the keyframe gives only the camera:
       <range> children would be checked and then ignored. -->
  <keyframe azimuth="35" zenith="65" zoom="1.5"/>
</job>
