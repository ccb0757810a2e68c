fmpc_add_test(NAME common_tests
  SOURCES text_test.cpp
  DEPS fmpc::common)
