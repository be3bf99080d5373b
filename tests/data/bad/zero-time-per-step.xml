<!-- expect 3: dataset time-per-step="0" is out of range (0, 1e+30] -->
<job kind="samples" name="x">
  <dataset source="gen:taylor-green" resolution="16" time-per-step="0"/>
  <samples/>
</job>
