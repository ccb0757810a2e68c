fmpc_add_module(NAME common
  SOURCES error.cpp
  DEPS Eigen3::Eigen)
