fmpc_add_test(NAME geometry_tests
  SOURCES segments_test.cpp spline_test.cpp projection_test.cpp track_test.cpp path_file_test.cpp
          speed_profile_test.cpp options_test.cpp heap_test.cpp
  DEPS fmpc::geometry)
