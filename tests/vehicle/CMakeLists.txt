fmpc_add_test(NAME vehicle_tests
  SOURCES tyre_test.cpp plant_test.cpp maneuver_test.cpp params_test.cpp mismatch_test.cpp
  DEPS fmpc::vehicle)

# The shipped vehicle files, loaded through the YAML reader (a higher layer;
# tests may link it).
if(TARGET fmpc::io)
  fmpc_add_test(NAME vehicle_files_tests
    SOURCES vehicle_files_test.cpp
    DEPS fmpc::vehicle fmpc::io)
endif()
