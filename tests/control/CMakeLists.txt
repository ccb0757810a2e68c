fmpc_add_test(NAME control_tests
  SOURCES discretize_test.cpp horizon_test.cpp mpc_test.cpp estimator_test.cpp rti_test.cpp
          common_cost_test.cpp
  DEPS fmpc::control fmpc::geometry)
fmpc_add_test(NAME allocation_tests SOURCES allocation_test.cpp DEPS fmpc::control fmpc::vehicle)
