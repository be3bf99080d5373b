<!-- expect 5: compositing strategy="tree" must be one of auto|binary-swap|direct-send|radix-k|shared-memory -->
<job kind="image">
  <dataset source="gen:marschner-lobb"/>
  <image width="64" height="64"/>
  <compositing strategy="tree"/>
  <keyframe/>
</job>
