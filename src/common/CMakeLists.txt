fmpc_add_module(NAME common
  SOURCES error.cpp text.cpp
  DEPS Eigen3::Eigen)
