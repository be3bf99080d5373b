volfarm_test(animation_tests
  SOURCES keyframe_timeline_test.cpp keyframe_path_test.cpp spline_camera_path_test.cpp
          subtitle_cues_test.cpp time_sample_test.cpp
  LIBS farm_animation
  TIMEOUT 60)

# Paths over the poles, rendered frame by frame (a made-up volume and the ITK
# T1 head imported with farm-convert).
volfarm_test(animation_pole_render_test
  SOURCES pole_path_render_test.cpp
  LIBS farm_animation farm_io
  TIMEOUT 120)
add_dependencies(animation_pole_render_test farm-convert)
