fmpc_add_module(NAME qp
  SOURCES
    active_set.cpp
    dual_active_set.cpp
    hessian_factor.cpp
    interior_point.cpp
    kkt.cpp
    problem_file.cpp
    qp_solver.cpp
  DEPS fmpc::common Eigen3::Eigen)
