fmpc_add_test(NAME io_tests
  SOURCES options_yaml_test.cpp json_test.cpp files_test.cpp
  DEPS fmpc::io)
target_link_libraries(io_tests PRIVATE nlohmann_json::nlohmann_json)
