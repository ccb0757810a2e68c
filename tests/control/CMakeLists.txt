fmpc_add_test(NAME control_tests
  SOURCES discretize_test.cpp horizon_test.cpp
  DEPS fmpc::control)
