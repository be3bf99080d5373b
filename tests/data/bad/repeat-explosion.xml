<!-- expect 6: repeat count="1000" makes more than 100000 keyframes (1000 inside, 0 before) -->
<job kind="video">
  <dataset source="gen:marschner-lobb"/>
  <video width="64" height="64"/>
  <repeat count="1000">
    <repeat count="1000">
      <repeat count="1000"><keyframe/></repeat>
    </repeat>
  </repeat>
</job>
