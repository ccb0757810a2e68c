fmpc_add_module(NAME control
  SOURCES horizon.cpp controller.cpp mpc.cpp allocation.cpp factory.cpp estimator.cpp
    force_limits.cpp common_cost.cpp
  DEPS fmpc::common fmpc::model fmpc::qp fmpc::vehicle Eigen3::Eigen)
