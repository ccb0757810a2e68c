fmpc_add_module(NAME vehicle
  SOURCES params.cpp tyre.cpp plant.cpp maneuver.cpp
  DEPS fmpc::common Eigen3::Eigen)
