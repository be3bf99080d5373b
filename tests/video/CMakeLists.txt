volfarm_test(video_tests
  SOURCES video_encoder_test.cpp
  LIBS farm_video
  TIMEOUT 120)
