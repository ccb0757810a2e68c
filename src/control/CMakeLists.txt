fmpc_add_module(NAME control
  SOURCES horizon.cpp
  DEPS fmpc::common Eigen3::Eigen)
