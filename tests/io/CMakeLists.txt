fmpc_add_test(NAME io_tests
  SOURCES options_yaml_test.cpp json_test.cpp scenario_file_test.cpp
  DEPS fmpc::io)
