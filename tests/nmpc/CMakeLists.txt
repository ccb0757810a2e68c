fmpc_add_test(NAME nmpc_tests SOURCES nmpc_test.cpp DEPS fmpc::nmpc fmpc::control fmpc::geometry)
