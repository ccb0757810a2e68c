fmpc_add_test(NAME scenario_tests
  SOURCES scenario_file_test.cpp
  DEPS fmpc::scenario)
