<!-- expect 2: root element must be <job> -->
<render kind="image">
  <dataset source="gen:marschner-lobb"/>
</render>
