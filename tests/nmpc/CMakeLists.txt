fmpc_add_test(NAME nmpc_tests SOURCES nmpc_test.cpp nmpc_closed_loop_test.cpp
  nmpc_rti_convergence_test.cpp
  DEPS fmpc::nmpc fmpc::fmpc)
