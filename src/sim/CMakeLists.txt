fmpc_add_module(NAME sim
  SOURCES metrics.cpp
  DEPS fmpc::common)
