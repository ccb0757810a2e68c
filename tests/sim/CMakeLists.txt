fmpc_add_test(NAME sim_tests
  SOURCES metrics_test.cpp closed_loop_test.cpp parts_test.cpp robust_test.cpp disturbance_test.cpp
          warm_start_test.cpp
  DEPS fmpc::sim fmpc::scenario)
