fmpc_add_module(NAME sim
  SOURCES metrics.cpp kinodynamic_plant.cpp runner.cpp
  DEPS fmpc::common fmpc::geometry fmpc::model fmpc::vehicle fmpc::control)
