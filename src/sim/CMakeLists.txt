fmpc_add_module(NAME sim
  SOURCES metrics.cpp disturbance.cpp kinodynamic_plant.cpp plants.cpp termination.cpp logger.cpp
    runner.cpp
  DEPS fmpc::common fmpc::geometry fmpc::model fmpc::vehicle fmpc::control)
