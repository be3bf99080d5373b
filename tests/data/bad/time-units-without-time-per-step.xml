<!-- expect 3: dataset time-units needs time-per-step="..." (the physical time between two steps) -->
<job kind="samples" name="x">
  <dataset source="gen:taylor-green" resolution="16" units="1/s" time-units="s"/>
  <samples/>
</job>
