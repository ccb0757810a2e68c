fmpc_add_test(NAME model_tests
  SOURCES types_test.cpp sideslip_test.cpp tracking_model_test.cpp flat_maps_test.cpp
          exactness_test.cpp
  DEPS fmpc::model)
