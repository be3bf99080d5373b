<!-- expect 3: dataset units="kilograms per cubic metre of the fluid" is longer than 32 bytes -->
<job kind="samples" name="x">
  <dataset source="gen:taylor-green" resolution="16" units="kilograms per cubic metre of the fluid"/>
  <samples/>
</job>
