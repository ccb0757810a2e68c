fmpc_add_test(NAME io_tests
  SOURCES options_yaml_test.cpp json_test.cpp files_test.cpp
  DEPS fmpc::io)
