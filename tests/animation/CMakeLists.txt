volfarm_test(animation_tests
  SOURCES keyframe_timeline_test.cpp keyframe_path_test.cpp spline_camera_path_test.cpp
          subtitle_cues_test.cpp time_sample_test.cpp
  LIBS farm_animation
  TIMEOUT 60)
