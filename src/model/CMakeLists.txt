fmpc_add_module(NAME model
  SOURCES model_params.cpp sideslip.cpp tracking_model.cpp flat_maps.cpp
  DEPS fmpc::common Eigen3::Eigen)
