<!-- expect 37: repeats nest more than 32 deep -->
<job kind="video">
  <dataset source="gen:marschner-lobb"/>
  <video width="64" height="64"/>
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
  <repeat count="1">
<keyframe/>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</repeat>
</job>
