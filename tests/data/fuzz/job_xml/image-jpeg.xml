<job kind="image"><dataset source="gen:sphere-shells" resolution="48"/><image width="64" height="48" format="jpeg" jpeg-quality="80" background="#ffffff"/><keyframe azimuth="90" zenith="90"/></job>
