<?xml version="1.0" encoding="UTF-8"?>
<!-- The sample-image set ("object movie") of the thesis configuration:
     5 rings x 18 views of 256x256 per time step, six Gaussian opacity maps per
     view packed three per RGB JPEG (quality 60, the maps 70), for the 4 time steps of the
     decaying Taylor-Green vortex at 96^3. The keyframe only adds a colour strip
     per ring rendered with its ranges (its camera and time are not used: the
     views are the rings', at zoom 1). The dataset's units and time per step
     (in the flow's own scales, velocity U and length L) are what the explorer
     shows on its axis and time slider.
     Render:  farm-render examples/samples-taylor-green.xml -o tg-samples/
     (the output is a folder: strips plus manifest.json and manifest.xml) -->
<job kind="samples" name="samples-taylor-green">
  <dataset source="gen:taylor-green" resolution="96" timesteps="4" units="U/L" time-per-step="1" time-units="L/U"/>
  <quality step="0.5" early-termination="0.998" interpolation="trilinear"/>
  <transfer curves="6" sigma="0.04"/>
  <samples zenith-steps="5" azimuth-steps="18" width="256" height="256" jpeg-quality="60" timesteps="all"/>
  <keyframe>
    <range index="2" color="#2a6fdb" alpha="0.08"/>
    <range index="4" color="#f2c14e" alpha="0.5"/>
    <range index="5" color="#e4572e" alpha="0.9"/>
  </keyframe>
</job>
