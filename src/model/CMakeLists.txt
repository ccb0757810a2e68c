fmpc_add_module(NAME model
  SOURCES sideslip.cpp tracking_model.cpp flat_maps.cpp reference.cpp
  DEPS fmpc::common fmpc::geometry Eigen3::Eigen)
