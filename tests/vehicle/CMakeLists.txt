fmpc_add_test(NAME vehicle_tests
  SOURCES tyre_test.cpp plant_test.cpp maneuver_test.cpp params_test.cpp
  DEPS fmpc::vehicle)
