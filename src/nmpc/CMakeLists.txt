# fmpc::nmpc: the nonlinear MPC reference on IPOPT (include/fmpc/nmpc/nmpc.hpp).
# Outside the umbrella fmpc::fmpc and the embedded layers: only programs that
# link it (the CLI, the Python package, its tests and the benchmarks) reach
# IPOPT, and they add `nmpc` to the controller table by nmpc::RegisterNmpc().
# Ceres is used for its header-only Jet (ceres/jet.h) only; libceres is not linked.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET GLOBAL ipopt)
find_path(CERES_JET_INCLUDE_DIR ceres/jet.h REQUIRED)
fmpc_add_module(NAME nmpc
  SOURCES nmpc.cpp transcription.cpp
  DEPS fmpc::control Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::IPOPT)
target_include_directories(fmpc_nmpc SYSTEM PRIVATE ${CERES_JET_INCLUDE_DIR})
